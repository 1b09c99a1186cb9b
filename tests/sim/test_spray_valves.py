"""The world side of the boom: valve commands → litres drawn from the tanks."""

from types import SimpleNamespace

import pytest

from agritwin.sim.spray_valves import SprayValves, ValveParams


def test_valves_draw_what_the_nozzles_sprayed():
    drawn = []
    tanks = SimpleNamespace(draw=lambda tank, litres: drawn.append((tank, litres)) or litres)
    v = SprayValves(ValveParams(flow_lpm=0.6, open_latency_s=0.03, close_latency_s=0.02, tanks=("broad", "narrow")),
                    tanks)
    v.command(1.0, 0b10, 0.1)          # valve 1 (narrow): sprays 1.03 .. 1.12
    v.command(1.1, 0b10, 0.05)         # continues before it stops: now until 1.17
    for k in range(100, 130):
        v.step(k / 100, (k + 1) / 100)
    assert {t for t, _ in drawn} == {"narrow"}
    assert sum(l for _, l in drawn) == pytest.approx(0.6 / 60 * (1.17 - 1.03))


def test_a_zero_duration_closes_an_open_valve():
    drawn = []
    tanks = SimpleNamespace(draw=lambda tank, litres: drawn.append(litres) or litres)
    v = SprayValves(ValveParams(flow_lpm=0.6, open_latency_s=0.0, close_latency_s=0.0, tanks=("broad",)), tanks)
    v.command(0.0, 0b1, 1.0)
    v.command(0.5, 0b1, 0.0)
    v.step(0.0, 2.0)
    assert sum(drawn) == pytest.approx(0.6 / 60 * 0.5)
