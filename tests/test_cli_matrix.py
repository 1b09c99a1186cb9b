"""Bad input across every command (issue 19): exit status 2, one line on stderr naming the problem, no traceback,
no hang, no output left behind. Most cases call agritwin.cli.main in this process (a subprocess costs ~1 s to
start); a handful run as real subprocesses to prove the same holds at the process boundary."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from agritwin.cli import main

FIELD = str(Path("assets/fields/demo-6rows.yaml").resolve())
SCENARIO = str(Path("scenarios/quickstart.yaml").resolve())
SUBPROCESS_TIMEOUT_S = 10


@pytest.fixture(scope="module")
def bad(tmp_path_factory):
    """Bad files, written once: name -> path."""
    d = tmp_path_factory.mktemp("bad")
    good = Path(SCENARIO).read_text().replace("file: demo-6rows.yaml", f"file: {FIELD}")
    files = {
        "binary": b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe",
        "latin1": "name: café\n".encode("latin-1"),
        "deep": ("a: " + "[" * 20000 + "]" * 20000).encode(),
        "laughs": ("name: x\na0: &a0 [1,1,1,1,1,1,1,1,1]\n" + "".join(
            f"a{i}: &a{i} [" + ",".join([f"*a{i - 1}"] * 9) + "]\n" for i in range(1, 9))
            + "robots: [{id: r1, hal: *a8}]\ncontrol: {rate_hz: bad}\n").encode(),
        "dup": good.replace("seed: 7", "seed: 7\nseed: 8").encode(),
        "neg_seed": good.replace("seed: 7", "seed: -5").encode(),
        "rate0": good.replace("seed: 7", "seed: 7\ncontrol: {rate_hz: 0}").encode(),
        "step0": good.replace("seed: 7", "seed: 7\ncontrol: {turn_path_step_m: 0}").encode(),
        "yawnan": good.replace("seed: 7", "seed: 7\ncontrol: {max_yaw_rate_radps: .nan}").encode(),
        "hugefield": Path(FIELD).read_text().replace("count: 6", "count: 1000").replace(
            "length_m: 20.0", "length_m: 2000.0").replace("density_per_m2: 1.0", "density_per_m2: 50").replace(
            "[[-3.5, -3.5], [23.5, -3.5], [23.5, 7.25], [-3.5, 7.25]]",
            "[[-3.5, -3.5], [2003.5, -3.5], [2003.5, 753], [-3.5, 753]]").encode(),
        "hal_latin1": "hal:\n  imu: {driver: caf\xe9}\n".encode("latin-1"),
    }
    paths = {}
    for name, data in files.items():
        paths[name] = d / f"{name}.yaml"
        paths[name].write_bytes(data)
    big = d / "big.yaml"
    with big.open("wb") as fh:
        fh.write(b"name: x\n")
        fh.truncate(50_000_000)
    paths["big"] = big
    paths["a_file"] = d / "a_file"
    paths["a_file"].write_text("x")
    return paths


OUT = "{out}"  # replaced by a fresh folder under tmp_path, which must stay empty

CASES = [
    # (argv, words the message must contain); {name} = a bad file from the fixture
    (["run", "{binary}"], "not UTF-8"),
    (["run", "{latin1}"], "not UTF-8"),
    (["run", "{deep}"], "nested more than"),
    (["run", "{laughs}"], "aliases are expanded"),
    (["run", "{dup}"], "duplicate key 'seed'"),
    (["run", "{big}"], "larger than"),
    (["run", "{neg_seed}"], "seed"),
    (["run", "{rate0}"], "control.rate_hz"),
    (["run", "{step0}"], "control.turn_path_step_m"),
    (["run", "{yawnan}"], "control.max_yaw_rate_radps"),
    (["run", "/no/such/scenario.yaml"], "no such file"),
    (["run", SCENARIO, "--seed", "-1"], "--seed"),
    (["run", SCENARIO, "--duration", "nan"], "--duration"),
    (["run", SCENARIO, "--duration", "-3"], "--duration"),
    (["run", SCENARIO, "--duration", "inf"], "--duration"),
    (["run", SCENARIO, "--out", "{a_file}"], "not a folder"),
    (["run", SCENARIO, "--out", "{a_file}/sub"], "is a file"),
    (["run", SCENARIO, "--out", "/proc/agritwin-i19/out"], "cannot write"),
    (["render", SCENARIO, "--out", OUT + "/frame"], "unknown image type"),
    (["render", SCENARIO, "--out", OUT], "is a folder"),
    (["render", SCENARIO, "--seed", "-1"], "--seed"),
    (["render", "{binary}", "--out", OUT + "/f.png"], "not UTF-8"),
    (["render", SCENARIO, "--robot", "nobody", "--out", OUT + "/f.png"], "no robot 'nobody'"),
    (["field", FIELD, "--truth", OUT, "--out", OUT + "/m.png"], "--truth"),
    (["field", FIELD, "--out", OUT], "is a folder"),
    (["field", FIELD, "--out", OUT + "/m.txt"], "unknown image type"),
    (["field", FIELD, "--seed", "-1"], "--seed"),
    (["field", "{latin1}", "--out", OUT + "/m.png"], "not UTF-8"),
    (["field", "{hugefield}", "--out", OUT + "/m.png"], "field too large"),
    (["plan", FIELD, "--robots", "0"], "--robots"),
    (["plan", FIELD, "--robots", "many"], "--robots"),
    (["plan", "{dup}"], "duplicate key"),
    (["plan", FIELD, "--out", OUT], "is a folder"),
    (["hal", "imu", "--port", "-", "--count", "-1"], "--count"),
    (["hal", "imu", "--port", "-", "--duration", "nan"], "--duration"),
    (["hal", "gps", "--port", "-", "--baud", "0"], "--baud"),
    (["hal", "probe", "{hal_latin1}"], "not UTF-8"),
    (["hal", "probe", "{deep}"], "nested more than"),
    (["hal", "probe", FIELD, "--seconds", "nan"], "--seconds"),
    (["central", FIELD, "--speed", "inf"], "--speed"),
    (["central", FIELD, "--robots", "0"], "--robots"),
    (["central", FIELD, "--port", "70000"], "--port"),
    (["central", "{binary}"], "not UTF-8"),
    (["central", FIELD, "--out", OUT], "is a folder"),
    (["mirror", "--scenario", "{latin1}"], "not UTF-8"),
    (["mirror", "--port", "-1"], "--port"),
    (["mirror", "--field", FIELD, "--seed", "-1"], "--seed"),
    (["mirror", "--replay-speed", "nan"], "--replay-speed"),
    (["robot", "ws://127.0.0.1:1/", "--id", "r1", "--speed", "inf"], "--speed"),
    (["robot", "ws://127.0.0.1:1/", "--id", "r1", "--timeout", "nan"], "--timeout"),
    (["schema", "--out", OUT], "is a folder"),
    (["bench", "sim", "--frames", "0"], "--frames"),
    (["weeds", "train", "--out", OUT], "is a folder"),
    (["weeds", "table", "--train-seeds", "0"], "--train-seeds"),
    (["nosuchcommand"], "invalid choice"),
]

SUBPROCESS = {0, 12, 23, 33, 39}  # indices run as real processes too


def _argv(template, bad, out):
    return [a.replace(OUT, str(out)).format(**{k: str(v) for k, v in bad.items()}) for a in template]


def check(code, err, words, out):
    assert code == 2, err
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("agritwin"), lines[0]
    assert words in lines[0], lines[0]
    assert len(lines[0]) < 400
    assert not out.exists() or not any(out.iterdir()), f"{out} was written: {list(out.iterdir())}"


@pytest.mark.parametrize("k", range(len(CASES)), ids=[" ".join(c[0])[:60] for c in CASES])
def test_bad_input_in_process(k, bad, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a default output (frame.png, runs/) would land here
    out = tmp_path / "out"
    out.mkdir()
    template, words = CASES[k]
    try:
        code = main(_argv(template, bad, out))
    except SystemExit as exc:  # argparse's usage errors
        code = exc.code
    err = capsys.readouterr().err
    check(code, err, words, out)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


@pytest.mark.parametrize("k", sorted(SUBPROCESS), ids=[" ".join(CASES[k][0])[:60] for k in sorted(SUBPROCESS)])
def test_bad_input_as_a_process(k, bad, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    template, words = CASES[k]
    env = {**os.environ, "PYTHONPATH": str(Path.cwd())}
    proc = subprocess.run([sys.executable, "-m", "agritwin.cli", *_argv(template, bad, out)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=SUBPROCESS_TIMEOUT_S, env=env)
    check(proc.returncode, proc.stderr, words, out)
    assert proc.stdout == ""


def test_the_matrix_is_big_enough():
    assert len(CASES) >= 40 and len({c[0][0] for c in CASES}) >= 10
