"""Sweep files: which scenarios, which seeds, which grid of overrides. Expanded into one planned run per cell × seed.

A grid key is a dotted path into the scenario file (`robots.0.speed_mps`, `field.overrides.plants.gap_fraction`):
numbers index lists, missing mappings on the way are created (so overrides can name keys the file leaves out).
Every cell is validated as a scenario before anything runs, so a typo fails in a second, not after an hour.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional, Union

from pydantic import Field, model_validator

from agritwin.config import read_yaml, validate
from agritwin.errors import ScenarioError
from agritwin.strict_model import StrictModel

MAX_RUNS = 100_000


class SeedRange(StrictModel):
    start: int = 0
    count: int = Field(gt=0, le=MAX_RUNS)


class SweepFile(StrictModel):
    scenario: Union[str, list[str]]
    duration_s: Optional[float] = Field(None, gt=0, le=36000)
    seeds: Union[SeedRange, list[int]] = SeedRange(start=0, count=1)
    grid: dict[str, list[Any]] = Field(default_factory=dict)
    timeout_s: Optional[float] = Field(None, gt=0, description="a run taking longer (wall clock) is stopped")

    @model_validator(mode="after")
    def _check(self) -> "SweepFile":
        if isinstance(self.scenario, list) and not self.scenario:
            raise ValueError("scenario: give at least one scenario file")
        if isinstance(self.seeds, list):
            if not self.seeds:
                raise ValueError("seeds: give at least one seed")
            if len(set(self.seeds)) != len(self.seeds):
                raise ValueError("seeds: repeated seed")
        for key, values in self.grid.items():
            if not values:
                raise ValueError(f"grid.{key}: give at least one value")
            if not key or any(not part for part in key.split(".")):
                raise ValueError(f"grid: '{key}' is not a dotted path (e.g. robots.0.speed_mps)")
        return self


@dataclass(frozen=True)
class PlannedRun:
    """One run of the sweep: a scenario with the cell's overrides applied, one seed."""

    run_id: str  # the key: resolved scenario + field + seed + duration + code version
    index: int  # position in the plan (results are written in this order, whatever finished first)
    scenario_file: str
    scenario_name: str
    cell: tuple[tuple[str, Any], ...]  # (grid key, value) in the sweep file's order
    seed: int
    duration_s: float
    data: dict  # the scenario mapping with the overrides applied, as a file would hold it

    def cell_label(self) -> str:
        return ", ".join(f"{k}={v}" for k, v in self.cell) or "(no grid)"


@dataclass(frozen=True)
class SweepPlan:
    source: Path
    grid_keys: tuple[str, ...]
    runs: tuple[PlannedRun, ...]
    timeout_s: Optional[float]
    code_version: str


def set_dotted(data: dict, key: str, value: Any) -> dict:
    """A copy of `data` with `value` at the dotted path `key` (numbers index lists)."""
    out = copy.deepcopy(data)
    node: Any = out
    parts = key.split(".")
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        where = ".".join(parts[:depth + 1])
        if isinstance(node, list):
            if not part.lstrip("-").isdigit():
                raise ScenarioError(f"{where}: '{part}' indexes a list, give a number")
            i = int(part)
            if not 0 <= i < len(node):
                raise ScenarioError(f"{where}: index {i} out of range (the list has {len(node)} items)")
            if last:
                node[i] = copy.deepcopy(value)
            else:
                node = node[i]
            continue
        if not isinstance(node, dict):
            raise ScenarioError(f"{where}: cannot go into a {type(node).__name__}")
        if last:
            node[part] = copy.deepcopy(value)
        else:
            if node.get(part) is None:
                node[part] = {}
            node = node[part]
    return out


def run_key(resolved: dict, *, seed: int, duration_s: float, code_version: str) -> str:
    blob = json.dumps({"run": resolved, "seed": seed, "duration_s": duration_s, "code": code_version},
                      sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def load_sweep(path: Path | str, *, code_version: str) -> SweepPlan:
    """Read, validate and expand a sweep file; every cell is checked as a scenario. Errors: ScenarioError."""
    from agritwin.scenario import scenario_from_data

    path = Path(path)
    spec = validate(SweepFile, read_yaml(path), source=path)
    files = [spec.scenario] if isinstance(spec.scenario, str) else list(spec.scenario)
    seeds = (list(spec.seeds) if isinstance(spec.seeds, list)
             else list(range(spec.seeds.start, spec.seeds.start + spec.seeds.count)))
    keys = tuple(spec.grid)
    cells = list(itertools.product(*(spec.grid[k] for k in keys)))
    total = len(files) * len(cells) * len(seeds)
    if total > MAX_RUNS:
        raise ScenarioError(f"{path}: {total} runs planned, more than {MAX_RUNS}")
    runs = []
    for name in files:
        scenario_path = _find_scenario(name, relative_to=path.parent, source=path)
        base = read_yaml(scenario_path)
        for values in cells:
            cell = tuple(zip(keys, values))
            data = base
            label = ", ".join(f"{k}={v}" for k, v in cell)
            try:
                for k, v in cell:
                    data = set_dotted(data, k, v)
                scenario, field = scenario_from_data(data, path=scenario_path)
            except ScenarioError as exc:
                raise ScenarioError(f"{path}: grid cell {label or '(none)'}: {exc}") from None
            duration = spec.duration_s if spec.duration_s is not None else scenario.duration_s
            resolved = {"scenario": scenario.model_dump(mode="json"), "field": field.model_dump(mode="json")}
            for seed in seeds:
                runs.append(PlannedRun(
                    run_id=run_key(resolved, seed=seed, duration_s=duration, code_version=code_version),
                    index=len(runs), scenario_file=str(scenario_path), scenario_name=scenario.name, cell=cell,
                    seed=seed, duration_s=duration, data=data))
    ids = [r.run_id for r in runs]
    if len(set(ids)) != len(ids):
        raise ScenarioError(f"{path}: two runs of the sweep are the same run (a scenario listed twice, or a grid "
                            f"value repeated)")
    return SweepPlan(source=path, grid_keys=keys, runs=tuple(runs), timeout_s=spec.timeout_s,
                     code_version=code_version)


def _find_scenario(name: str, *, relative_to: Path, source: Path) -> Path:
    """As given, next to the sweep file, or a shipped scenario by name ("straight")."""
    from agritwin.resources import scenario_path

    candidates = [Path(name), relative_to / name]
    for c in candidates:
        if c.is_file():
            return c
    shipped = scenario_path(name)
    if shipped is not None:
        return shipped
    raise ScenarioError(f"{source}: scenario: '{name}' not found (as given, next to the sweep file, or shipped)")
