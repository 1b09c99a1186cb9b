"""`agritwin compare A B [--metric M ...] [--threshold F] [--abs X] [--all]`: is B worse than A? Exit 1 if so."""

from __future__ import annotations

from pathlib import Path

from agritwin.errors import ScenarioError


def register(sub) -> None:
    p = sub.add_parser("compare", help="paired comparison of two sweeps (or runs); exit 1 when B is worse than A")
    p.add_argument("a", type=Path, help="the reference: a sweep folder, a run folder, results.csv or metrics.json")
    p.add_argument("b", type=Path, help="the candidate, matched to A on scenario, cell, robot and seed")
    p.add_argument("--metric", action="append", dest="metrics", metavar="NAME",
                   help="a metric that decides (repeatable; default cte_rms_m, cte_p95_m, plants_damaged)")
    p.add_argument("--threshold", type=float, default=0.10,
                   help="B is worse when the interval of its worsening lies beyond this fraction of A's mean "
                        "(default 0.10)")
    p.add_argument("--abs", type=float, default=0.0, dest="threshold_abs",
                   help="plus this much in the metric's unit (default 0)")
    p.add_argument("--all", action="store_true", help="show every common metric, not only the deciding ones")
    p.set_defaults(func=run)


def run(args) -> int:
    from agritwin.sweep.compare import DEFAULT_CHECKED, DIRECTION, CompareParams, compare_tables, format_table, load_table

    if args.threshold < 0 or args.threshold_abs < 0:
        raise ScenarioError("--threshold and --abs: must be >= 0")
    metrics = tuple(args.metrics or DEFAULT_CHECKED)
    unknown = [m for m in metrics if m not in DIRECTION]
    if unknown:
        raise ScenarioError(f"--metric {unknown[0]}: no known better direction (known: {', '.join(sorted(DIRECTION))})")
    diffs = compare_tables(load_table(args.a), load_table(args.b),
                           params=CompareParams(metrics=metrics, threshold_rel=args.threshold,
                                                threshold_abs=args.threshold_abs))
    print(format_table(diffs, only_checked=not args.all))
    worse = [d for d in diffs if d.checked and d.worse]
    cells = len({d.cell for d in diffs})
    if worse:
        print(f"B is worse than A: {len(worse)} of {sum(d.checked for d in diffs)} checks in {cells} cells")
        return 1
    print(f"B is not worse than A beyond the threshold ({sum(d.checked for d in diffs)} checks in {cells} cells)")
    return 0
