"""The boundary between the on-board code and the simulation (docs/onboard.md): agritwin/robot/ imports nothing
from sim/, runner/, envs/ or PyBullet, through any module it imports; and a running on-board robot reaches the
world only through its HAL devices — walking everything it holds, past the HAL, finds no simulation object."""

import ast
import collections
import gc
import inspect
import types
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FORBIDDEN = ("agritwin.sim", "agritwin.runner", "agritwin.envs", "pybullet", "pybullet_data")


def _forbidden(name: str) -> bool:
    return any(name == f or name.startswith(f + ".") for f in FORBIDDEN)


def _module_file(name: str):
    base = ROOT.joinpath(*name.split("."))
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.exists():
            return path
    return None


def _imports(name: str, path: Path) -> set[str]:
    """Every module an import statement in the file names, at any depth (function-level imports too), with each
    parent package (importing a.b.c runs a/__init__ and a/b/__init__)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[:len(parts) - node.level + 1] + ([base] if base else []))
            targets = [base] + [f"{base}.{a.name}" for a in node.names]
        else:
            continue
        for t in targets:
            parts = t.split(".")
            out.update(".".join(parts[:k]) for k in range(1, len(parts) + 1))
    return out


def import_closure(start: list[str]) -> dict[str, str]:
    """module → the module that first imported it, over agritwin's own files (others are leaves)."""
    seen = {m: "(start)" for m in start}
    todo = collections.deque(start)
    while todo:
        name = todo.popleft()
        path = _module_file(name)
        if path is None:
            continue
        for dep in _imports(name, path):
            if dep not in seen and (dep.startswith("agritwin") and _module_file(dep) is not None or _forbidden(dep)):
                seen[dep] = name
                todo.append(dep)
    return seen


def robot_modules() -> list[str]:
    return sorted("agritwin.robot" + ("" if p.stem == "__init__" else "." + p.stem)
                  for p in (ROOT / "agritwin" / "robot").glob("*.py"))


def test_onboard_code_imports_nothing_of_the_simulation_transitively():
    closure = import_closure(robot_modules())
    bad = {m: by for m, by in closure.items() if _forbidden(m)}
    assert bad == {}, "on-board code reaches the simulation: " + ", ".join(f"{m} (imported by {by})" for m, by in bad.items())
    assert "agritwin.hal.interfaces" in closure and "agritwin.estimation.ekf" in closure   # the walk does walk


def test_the_import_walk_catches_a_forbidden_import(tmp_path, monkeypatch):
    """The check can fail: a module that imports the world through a helper is caught, with the culprit named."""
    import sys

    pkg = tmp_path / "agritwin"
    (pkg / "robot").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "robot" / "__init__.py").write_text("")
    (pkg / "robot" / "a.py").write_text("def f():\n    from . import helper\n")
    (pkg / "robot" / "helper.py").write_text("from agritwin.sim.world import World\n")
    (pkg / "sim").mkdir()
    (pkg / "sim" / "__init__.py").write_text("")
    (pkg / "sim" / "world.py").write_text("")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    closure = import_closure(["agritwin.robot.a"])
    assert closure["agritwin.sim.world"] == "agritwin.robot.helper"


def _is_world(obj) -> bool:
    mod = getattr(type(obj), "__module__", "") or ""
    if isinstance(obj, (types.FunctionType, types.MethodType)):
        mod = getattr(obj, "__module__", "") or ""
    return _forbidden(mod)


def world_objects_reachable(root, *, stop) -> list[str]:
    """Objects held by `root` (attributes, containers, closures, bound methods' selves), not entering the objects
    in `stop` (the HAL: its simulated backends are the world's side), modules, classes or function globals."""
    found, seen = [], {id(x) for x in stop}
    todo = collections.deque([(root, "robot")])
    while todo:
        obj, path = todo.popleft()
        if id(obj) in seen or isinstance(obj, (types.ModuleType, type, str, bytes, int, float, bool)):
            continue
        seen.add(id(obj))
        if _is_world(obj):
            found.append(f"{path}: {type(obj).__module__}.{type(obj).__qualname__}")
            continue
        if isinstance(obj, types.FunctionType):
            refs = [c.cell_contents for c in (obj.__closure__ or ()) if c.cell_contents is not None]
            refs += list(obj.__defaults__ or ()) + list((obj.__kwdefaults__ or {}).values())
        elif isinstance(obj, types.MethodType):
            refs = [obj.__self__, obj.__func__]
        elif inspect.isbuiltin(obj) or isinstance(obj, types.CodeType):
            continue
        else:
            refs = gc.get_referents(obj)
        for r in refs:
            todo.append((r, f"{path}>{type(r).__name__}"))
    return found


@pytest.fixture(scope="module")
def running_robot():
    """An on-board robot a second into a spraying run, its devices on the wire, taken from the runner."""
    from agritwin.runner.simrun import run_scenario
    from agritwin.scenario import load_scenario

    scenario, field = load_scenario("scenarios/spot-spray.yaml")
    scenario = scenario.model_copy(update={"transport": "wire"})
    caught = []

    def observe(t_s, view):
        if t_s >= 1.0 and not caught:
            robot = next(iter(view.harnesses.values())).onboard
            caught.append((robot, world_objects_reachable(robot, stop=_hal_objects(robot.hal)),
                           world_objects_reachable(robot, stop=())))
    run_scenario(scenario, field, duration_s=1.2, observer=observe)
    return caught[0]


def _hal_objects(hal) -> list:
    return [hal] + [getattr(hal, k) for k in ("imu", "gps", "encoders", "camera", "drive", "sprayer")
                    if getattr(hal, k) is not None]


def test_a_running_onboard_robot_holds_no_simulation_object(running_robot):
    robot, past_hal, _ = running_robot
    assert robot.loop.mode == "row" and robot.spray is not None
    assert past_hal == [], past_hal[:5]


def test_the_reference_walk_finds_the_world_behind_the_hal(running_robot):
    """The walk is not blind: through the HAL's simulated backends it does reach the world's objects."""
    assert running_robot[2]
