"""The simulated link: deterministic from the seed, loss near its rate, outages drop, latency and jitter bounds."""

import numpy as np
import pytest

from agritwin.errors import ScenarioError
from agritwin.fleet.link import DuplexLink, LinkParams, SimLink


def _run(params, seed, n=2000, dt=0.1):
    link = SimLink(params, np.random.default_rng(seed))
    got = []
    for k in range(n):
        link.send(k, k * dt)
        got += [(k * dt, p) for p in link.poll(k * dt)]
    got += [(1e9, p) for p in link.poll(1e9)]
    return link, got


def test_deterministic_from_seed():
    p = LinkParams(latency_s=0.2, jitter_s=0.1, loss=0.3, outages_s=((10.0, 20.0),))
    assert _run(p, 5)[1] == _run(p, 5)[1]
    assert _run(p, 5)[1] != _run(p, 6)[1]


def test_loss_rate_and_counters():
    link, got = _run(LinkParams(latency_s=0.0, jitter_s=0.0, loss=0.3), 1, n=5000)
    assert link.stats.sent == 5000
    assert link.stats.delivered == len(got) == 5000 - link.stats.lost_random
    assert 0.27 < link.stats.lost_random / 5000 < 0.33
    assert len({p for _, p in got}) == len(got)  # the link itself never duplicates


def test_outage_drops_everything_in_it():
    link, got = _run(LinkParams(latency_s=0.5, jitter_s=0.0, outages_s=((10.0, 30.0),)), 2, n=500)
    payloads = {p for _, p in got}
    # Sent in [9.5, 30): arrival or sending falls in the outage (the two boundary sends are not asserted).
    assert all(k in payloads for k in list(range(94)) + list(range(301, 500)))
    assert not any(k in payloads for k in range(96, 300))
    assert link.stats.lost_outage == 500 - len(payloads)


def test_latency_and_jitter():
    link, got = _run(LinkParams(latency_s=0.3, jitter_s=0.1), 3, n=1000, dt=0.01)
    # Measured at the 10 ms polls: up to one poll period late.
    delays = np.array([t - p * 0.01 for t, p in got if t < 1e9])
    assert delays.min() >= 0.0 and delays.max() < 0.3 + 5 * 0.1 + 0.011
    assert abs(delays.mean() - 0.3 - 0.005) < 0.02
    order = [p for _, p in got]
    assert order != sorted(order)  # jitter reorders


def test_duplex_streams_differ():
    d = DuplexLink.create(LinkParams(loss=0.5), np.random.default_rng(0))
    for k in range(100):
        d.uplink.send(k, 0.0)
        d.downlink.send(k, 0.0)
    assert d.uplink.poll(1.0) != d.downlink.poll(1.0)


@pytest.mark.parametrize("kwargs, key", [({"loss": 1.0}, "loss"), ({"latency_s": -1}, "latency_s"),
                                         ({"jitter_s": float("nan")}, "jitter_s"),
                                         ({"outages_s": ((5.0, 5.0),)}, r"outages_s\[0\]")])
def test_params_validated(kwargs, key):
    with pytest.raises(ScenarioError, match=f"^link.{key}:"):
        LinkParams(**kwargs)
