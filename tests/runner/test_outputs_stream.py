"""Run outputs that cannot be lost (issue 19): the trajectory streamed as recorded, files replaced atomically,
signals turned into one clean stop."""

import csv
import os
import signal
from dataclasses import dataclass, field

import pytest

from agritwin.atomic import write_bytes_atomic, write_text_atomic
from agritwin.errors import AgritwinError
from agritwin.runner.outputs import TrajectoryStream
from agritwin.runner.simrun import TRAJECTORY_COLUMNS
from agritwin.runner.stop import stop_signals


@dataclass
class Rec:
    samples: list = field(default_factory=list)


def sample(t, rid):
    return (t, rid, 1.0, 2.0, 0.1, None, None, None, 0.5, 0.0, "row", 2, 0.01, 0.0)


def rows_on_disk(path):
    with path.open(newline="") as fh:
        return list(csv.reader(fh))


def test_trajectory_rows_reach_the_disk_while_the_run_goes(tmp_path):
    path = tmp_path / "trajectory.csv"
    records = {"r1": Rec(), "r2": Rec()}
    stream = TrajectoryStream(path)
    assert rows_on_disk(path) == [list(TRAJECTORY_COLUMNS)]
    for k in range(3):
        for rid, rec in records.items():
            rec.samples.append(sample(k * 0.1, rid))
        stream.update(records)
        # Read by another file object, as after a kill -9: everything handed over so far is there.
        assert len(rows_on_disk(path)) == 1 + 2 * (k + 1)
    stream.update(records)  # nothing new: nothing repeated
    stream.close(records)
    rows = rows_on_disk(path)
    assert len(rows) == 7 and [r[1] for r in rows[1:]] == ["r1", "r2"] * 3
    assert rows[1][5] == "" and rows[1][0] == "0.000000"
    stream.update(records)  # after close: ignored, no error


def test_atomic_write_replaces_whole_or_not_at_all(tmp_path):
    path = tmp_path / "sub" / "metrics.json"
    write_text_atomic(path, "one")
    write_text_atomic(path, "two")
    assert path.read_text() == "two"
    assert sorted(p.name for p in path.parent.iterdir()) == ["metrics.json"]  # no temp file left
    with pytest.raises(AgritwinError, match="cannot write"):
        write_bytes_atomic(tmp_path / "sub" / "metrics.json" / "x", b"")


def test_first_signal_stops_later_ones_only_noted(capsys):
    before = signal.getsignal(signal.SIGINT)  # default_int_handler, or SIG_IGN in a pytest-xdist worker
    with stop_signals() as signals:
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(3):
            os.kill(os.getpid(), signal.SIGINT)  # would cut the writing short: only noted
        assert signals.received == 4 and signals.exit_status == 128 + signal.SIGTERM
    assert capsys.readouterr().err.count("still writing the results") == 3
    assert signal.getsignal(signal.SIGINT) is before  # put back as it was


def test_a_shielded_stop_does_not_interrupt():
    with stop_signals() as signals:
        with signals.shield():
            os.kill(os.getpid(), signal.SIGINT)
        assert signals.stopped
