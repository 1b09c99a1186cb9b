"""The one YAML reader (agritwin.yaml_reader): bounded in size, depth and aliases, strict UTF-8, no duplicate keys,
and errors that quote at most a short excerpt (issue 19)."""

import time

import pytest

from agritwin.config import read_yaml
from agritwin.errors import ScenarioError, excerpt
from agritwin.yaml_reader import YamlLimits, parse_yaml_text, read_yaml_file


def laughs(levels: int = 9, width: int = 9) -> str:
    text = "a0: &a0 [" + ", ".join(["1"] * width) + "]\n"
    for i in range(1, levels):
        text += f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * width) + "]\n"
    return text


def refuse(tmp_path, data, match):
    path = tmp_path / "bad.yaml"
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    with pytest.raises(ScenarioError, match=match) as info:
        read_yaml(path)
    message = str(info.value)
    assert "\n" not in message and len(message) < 300 and str(path) in message
    return message


def test_billion_laughs_is_refused_quickly(tmp_path):
    t0 = time.perf_counter()
    refuse(tmp_path, "name: x\n" + laughs() + "control: {rate_hz: *a8}\n", "once aliases are expanded")
    assert time.perf_counter() - t0 < 2.0


def test_too_many_aliases(tmp_path):
    text = "a: &a 1\nb: [" + ", ".join(["*a"] * 101) + "]\n"
    refuse(tmp_path, text, "more than 100 aliases")


def test_deep_nesting_is_one_line_not_a_recursion_error(tmp_path):
    refuse(tmp_path, "a: " + "[" * 20000 + "]" * 20000, "nested more than 32 levels")
    refuse(tmp_path, "a:\n" + "".join("  " * i + f"k{i}:\n" for i in range(1, 40)), "nested more than")


def test_large_file_refused_before_reading(tmp_path):
    path = tmp_path / "big.yaml"
    with path.open("wb") as fh:
        fh.write(b"name: x\n")
        fh.truncate(50_000_000)  # sparse: 50 MB without writing them
    t0 = time.perf_counter()
    with pytest.raises(ScenarioError, match="larger than 1000 kB"):
        read_yaml(path)
    assert time.perf_counter() - t0 < 1.0


@pytest.mark.parametrize("data, match", [
    (b"name: caf\xe9\n", r"line 1: not UTF-8 text \(byte 0xe9"),
    (b"\x89PNG\r\n\x1a\n\x00\x00", "not UTF-8 text|NUL"),
    (b"name: a\x00b\n", "NUL"),
    ("name: a\nname: b\n", "line 2: duplicate key 'name'"),
    ("robots:\n  - {id: r1, id: r2}\n", "duplicate key 'id'"),
    ("a: [1, 2\n", "cannot parse YAML"),
    ("- 1\n- 2\n", "expected a mapping"),
    ("{[1]: 2}\n", "mapping key|cannot parse"),
])
def test_bad_documents(tmp_path, data, match):
    refuse(tmp_path, data, match)


def test_folder_and_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match="is a folder"):
        read_yaml(tmp_path)
    with pytest.raises(ScenarioError, match="no such file"):
        read_yaml(tmp_path / "nope.yaml")


def test_good_documents_still_read():
    assert parse_yaml_text("a: &x {b: 1}\nc: *x\n<<: {d: 2}\n") == {"a": {"b": 1}, "c": {"b": 1}, "d": 2}
    assert parse_yaml_text("\ufeffname: x\n".removeprefix("\ufeff")) == {"name": "x"}
    assert parse_yaml_text("") is None


def test_limits_are_parameters(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("a: [[[1]]]\n")
    assert read_yaml_file(path) == {"a": [[[1]]]}
    with pytest.raises(ScenarioError, match="nested more than 3"):
        read_yaml_file(path, limits=YamlLimits(max_depth=3))


def test_excerpt_is_short_and_never_walks_containers():
    big = [[0] * 10] * 10
    assert excerpt(big) == "a list of 10 items"
    assert len(excerpt("x" * 10_000)) == 40
    assert excerpt(10 ** 400).startswith("an integer of about 40")
