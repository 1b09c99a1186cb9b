"""The one YAML reader for every file a person hands us: bounded in size, depth and aliases, strict UTF-8,
duplicate keys rejected. Errors are ScenarioError with at most a short excerpt of the input.

PyYAML's safe loader is safe against code execution but not against resource exhaustion: aliases share one
object, so a "billion laughs" document stays small in memory until something (a repr in an error message, a
deep copy in a merge) walks it; a deeply nested document overflows the composer's recursion. The limits below
are far above any real scenario (the largest in scenarios/ is ~3 kB, 6 levels deep, no aliases).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from agritwin.errors import ScenarioError, excerpt

@dataclass(frozen=True)
class YamlLimits:
    max_bytes: int = 1_000_000
    max_depth: int = 32
    max_aliases: int = 100
    max_nodes: int = 200_000  # counted with every alias expanded, as a consumer walking the data sees it


class _BoundedLoader(yaml.SafeLoader):
    """SafeLoader that counts depth, aliases and nodes while composing, and refuses duplicate mapping keys."""

    limits = YamlLimits()

    def __init__(self, stream) -> None:
        super().__init__(stream)
        self._depth = 0
        self._aliases = 0

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            self._aliases += 1
            if self._aliases > self.limits.max_aliases:
                mark = self.peek_event().start_mark
                raise ScenarioError(f"line {mark.line + 1}: more than {self.limits.max_aliases} aliases (*name)")
        self._depth += 1
        try:
            if self._depth > self.limits.max_depth:
                mark = self.peek_event().start_mark
                raise ScenarioError(f"line {mark.line + 1}: nested more than {self.limits.max_depth} levels deep")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            self.flatten_mapping(node)  # merge keys (<<) may legitimately repeat a key: they are resolved first
            seen = set()
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=True)
                try:
                    fresh = key not in seen
                except TypeError:
                    raise yaml.constructor.ConstructorError(
                        None, None, "a mapping key must be a plain value", key_node.start_mark) from None
                if not fresh:
                    raise ScenarioError(f"line {key_node.start_mark.line + 1}: duplicate key {excerpt(key)}")
                seen.add(key)
        return super().construct_mapping(node, deep=deep)


def _expanded_size(node, memo: dict) -> int:
    """Values in the document with aliases expanded; each distinct node is sized once (depth is bounded)."""
    key = id(node)
    if key not in memo:
        if isinstance(node, yaml.SequenceNode):
            memo[key] = 1 + sum(_expanded_size(n, memo) for n in node.value)
        elif isinstance(node, yaml.MappingNode):
            memo[key] = 1 + sum(_expanded_size(k, memo) + _expanded_size(v, memo) for k, v in node.value)
        else:
            memo[key] = 1
    return memo[key]


def parse_yaml_text(text: str, *, limits: YamlLimits = YamlLimits()) -> Any:
    """Parse one YAML document under `limits`. Raises ScenarioError (without the source; callers add it)."""
    loader_cls = type("_Loader", (_BoundedLoader,), {"limits": limits})
    loader = None
    try:
        loader = loader_cls(text)  # the reader checks the characters here already
        node = loader.get_single_node()
        if node is None:
            return None
        if _expanded_size(node, {}) > limits.max_nodes:
            raise ScenarioError(f"more than {limits.max_nodes} values once aliases are expanded")
        return loader.construct_document(node)
    except yaml.reader.ReaderError as exc:  # a control character: found by fuzzing (tests/fuzz)
        line = text[: exc.position].count("\n") + 1
        raise ScenarioError(f"line {line}: character U+{exc.character:04X} is not allowed in YAML") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark is not None else ""
        problem = getattr(exc, "problem", None) or "not valid YAML"
        raise ScenarioError(f"{where}cannot parse YAML ({excerpt(problem, limit_chars=80)[1:-1]})") from None
    except RecursionError:
        raise ScenarioError("nested too deeply") from None
    finally:
        if loader is not None:
            loader.dispose()


def read_yaml_file(path: Path, *, limits: YamlLimits = YamlLimits()) -> Any:
    """Read and parse a YAML file: size checked before reading, bytes decoded as strict UTF-8."""
    path = Path(path)
    try:
        if path.is_dir():
            raise ScenarioError(f"{path}: is a folder, not a YAML file")
        with path.open("rb") as fh:
            # Read one byte more than allowed: a file that grows while we read is refused too.
            raw = fh.read(limits.max_bytes + 1)
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such file") from None
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if len(raw) > limits.max_bytes:
        raise ScenarioError(f"{path}: larger than {limits.max_bytes // 1000} kB; not a scenario or field file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise ScenarioError(f"{path}: line {line}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start})") from None
    if "\x00" in text:
        raise ScenarioError(f"{path}: contains NUL bytes; not a YAML text file")
    try:
        return parse_yaml_text(text.removeprefix("\ufeff"), limits=limits)
    except ScenarioError as exc:
        raise ScenarioError(f"{path}: {exc}") from None
