"""`agritwin regress [--update]`: the row-following regression against tests/regression/baseline.json."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("regress", help="compare row-following error with the committed baseline")
    p.add_argument("--update", action="store_true", help="rewrite the baseline with this run's figures, on purpose")
    p.add_argument("cases", nargs="*", help="cases to run (default: all)")
    p.set_defaults(func=run)


def run(args) -> int:
    from agritwin.errors import ScenarioError
    from agritwin.runner.regress import BASELINE_PATH, CASES, compare, load_baseline, run_case, write_baseline

    names = args.cases or list(CASES)
    unknown = [n for n in names if n not in CASES]
    if unknown:
        raise ScenarioError(f"regress: unknown case {unknown[0]!r} (known: {', '.join(CASES)})")
    baseline = load_baseline()
    results, problems = {}, []
    print(f"{'case':<12} {'rms cm':>7} {'p95 cm':>7} {'max cm':>7} {'damaged':>8}  vs baseline")
    for name in names:
        m = run_case(name)
        results[name] = m
        found = compare(name, m, baseline)
        problems += found
        base = baseline.get(name)
        if base:
            verdict = f"{base['cte_rms_m'] * 100:.2f} rms{'  WORSE' if found else ''}"
        else:
            verdict = "no baseline yet"
        print(f"{name:<12} {m['cte_rms_m'] * 100:>7.2f} {m['cte_p95_m'] * 100:>7.2f} {m['cte_max_m'] * 100:>7.2f} "
              f"{m['plants_damaged']:>8}  {verdict}")
    if args.update:
        write_baseline({**baseline, **results})
        print(f"baseline rewritten: {BASELINE_PATH}")
        return 0
    for line in problems:
        print(line)
    return 1 if problems else 0
