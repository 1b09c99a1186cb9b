"""Only what pyproject.toml cannot say: the repository's top-level assets/, scenarios/ and the regression baseline
are copied into the wheel as agritwin/_data/ (agritwin.resources finds them there when installed)."""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

# Repository path → path inside agritwin/_data/; agritwin/resources.py SHIPPED holds the same table.
SHIPPED = {
    "assets": "assets",
    "scenarios": "scenarios",
    "tests/regression/baseline.json": "regression/baseline.json",
}


class BuildWithData(build_py):
    def run(self):
        super().run()
        here = Path(__file__).resolve().parent
        target = Path(self.build_lib) / "agritwin" / "_data"
        for source, inside in SHIPPED.items():
            src, dst = here / source, target / inside
            if src.is_dir():
                shutil.copytree(src, dst, dirs_exist_ok=True, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
            else:
                dst.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(src, dst)


setup(cmdclass={"build_py": BuildWithData})
