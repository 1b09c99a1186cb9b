"""Where the shipped files are: field files, the robot's URDF, the scenarios, their schema, the regression baseline.

In a checkout they live at the top of the repository (assets/, scenarios/, tests/regression/); a built wheel carries
copies inside the package, in `agritwin/_data/` (setup.py's build step puts them there). Code finds them only through
this module, so it works the same from a checkout, an editable install and a wheel.
"""

from __future__ import annotations

import hashlib
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Optional

PACKAGED_DIR = "_data"
# Repository path → path inside agritwin/_data/ (setup.py copies these; nothing else is shipped this way).
SHIPPED = {
    "assets": "assets",
    "scenarios": "scenarios",
    "tests/regression/baseline.json": "regression/baseline.json",
}


@lru_cache(maxsize=None)
def _package_dir() -> Path:
    # A regular (not zipped) install: the package is a folder on disk, which PyBullet and YAML readers need.
    return Path(str(resources.files("agritwin")))


@lru_cache(maxsize=None)
def data_root() -> tuple[Path, bool]:
    """(root, packaged): the folder holding the shipped files and whether it is the wheel's copy."""
    packaged = _package_dir() / PACKAGED_DIR
    if packaged.is_dir():
        return packaged, True
    return _package_dir().parent, False


def shipped_path(repo_relative: str) -> Path:
    """A shipped file or folder named by its path in the repository (a key of SHIPPED or below one)."""
    root, packaged = data_root()
    if not packaged:
        return root / repo_relative
    for prefix, inside in SHIPPED.items():
        if repo_relative == prefix or repo_relative.startswith(prefix + "/"):
            return root / (inside + repo_relative[len(prefix):])
    raise KeyError(f"{repo_relative} is not shipped with the package")


def fields_dir() -> Path:
    return shipped_path("assets/fields")


def urdf_dir() -> Path:
    return shipped_path("assets/urdf")


def scenarios_dir() -> Path:
    return shipped_path("scenarios")


def baseline_path() -> Path:
    return shipped_path("tests/regression/baseline.json")


def scenario_path(name: str) -> Optional[Path]:
    """A shipped scenario by name ("straight", "straight.yaml"), or None."""
    for candidate in (scenarios_dir() / name, scenarios_dir() / f"{name}.yaml"):
        if candidate.is_file():
            return candidate
    return None


def shipped_or_given(path: Path) -> Path:
    """`path` when it exists, else the shipped scenario of that name (so `agritwin run quickstart` works anywhere)."""
    if Path(path).exists():
        return Path(path)
    return scenario_path(str(path)) or Path(path)


@lru_cache(maxsize=None)
def code_version() -> str:
    """The package version and a hash of its Python sources: two runs with the same code share it."""
    from agritwin import __version__

    digest = hashlib.sha256()
    pkg = _package_dir()
    for path in sorted(pkg.rglob("*.py")):
        digest.update(str(path.relative_to(pkg)).encode())
        digest.update(path.read_bytes())
    return f"{__version__}+{digest.hexdigest()[:12]}"
