"""`agritwin bench NAME`: speed measurements, kept out of the unit-test suite."""

from __future__ import annotations

import importlib
import importlib.util

from agritwin.bench import BENCHMARKS


def register(sub) -> None:
    parser = sub.add_parser("bench", help="measure speed (per-frame times, real-time factors)")
    names = sub_names = parser.add_subparsers(dest="bench", metavar="NAME")
    sub_names.required = True
    for name, module in BENCHMARKS.items():
        if importlib.util.find_spec(module) is None:
            continue
        mod = importlib.import_module(module)
        p = names.add_parser(name, help=(mod.__doc__ or "").strip().splitlines()[0] if mod.__doc__ else None)
        mod.add_arguments(p)
        p.set_defaults(func=mod.run)
