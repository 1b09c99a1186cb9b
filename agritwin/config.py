"""Reading YAML config at the edge: files become validated models once, errors become one line for people."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from agritwin.errors import ScenarioError
from agritwin.yaml_reader import read_yaml_file

M = TypeVar("M", bound=BaseModel)

REPO_ROOT = Path(__file__).resolve().parents[1]
FIELDS_DIR = REPO_ROOT / "assets" / "fields"
SCENARIOS_DIR = REPO_ROOT / "scenarios"


def key_path(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "(top level)"


def describe_validation_error(exc: ValidationError, *, prefix: str = "") -> str:
    errors = exc.errors()
    first = errors[0]
    loc = tuple(first.get("loc", ()))
    # Pydantic adds the failing union member / validator name to the path; people want the key only.
    loc = tuple(p for p in loc if not (isinstance(p, str) and ("[" in p or p.startswith("function-"))))
    path = key_path(tuple(prefix.split(".")) + loc if prefix else loc)
    msg = first.get("msg", "invalid value")
    if first.get("type") == "extra_forbidden":
        msg = "unknown key"
    elif first.get("type") == "missing":
        msg = "missing required key"
    msg = msg.removeprefix("Value error, ")
    more = f" (and {len(errors) - 1} more problem{'s' if len(errors) > 2 else ''})" if len(errors) > 1 else ""
    return f"{path}: {msg}{more}"


def read_yaml(path: Path) -> dict[str, Any]:
    """A YAML file whose top level is a mapping, read by the bounded reader (agritwin.yaml_reader)."""
    data = read_yaml_file(Path(path))
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: (top level): expected a mapping of keys, got {type(data).__name__}")
    return data


def deep_merge(base: dict, overrides: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def validate(model: type[M], data: dict, *, source: Path | str, prefix: str = "") -> M:
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(f"{source}: {describe_validation_error(exc, prefix=prefix)}") from None
