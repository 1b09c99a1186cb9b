"""`agritwin plan FIELD.yaml --robots N [--json] [--out plan.png]`: the fleet's coverage plan of a field."""

from __future__ import annotations

from pathlib import Path

from agritwin.errors import ScenarioError
from agritwin import cli_args
from agritwin.atomic import write_image_atomic


def register(sub) -> None:
    p = sub.add_parser("plan", help="plan the coverage of a field's rows by N robots")
    p.add_argument("field", type=Path, help="a field file (e.g. assets/fields/pond-field.yaml)")
    p.add_argument("--robots", type=cli_args.count, default=1, help="number of robots (default 1)")
    p.add_argument("--json", action="store_true", help="print the plan as JSON instead of a summary")
    p.add_argument("--out", type=Path, help="also draw the plan to this image (PNG)")
    p.set_defaults(func=run)


def run(args) -> int:
    from agritwin.fleet.plan import plan_field, plan_json
    from agritwin.scenario import load_field_spec

    if args.robots < 1:
        raise ScenarioError(f"--robots: at least one robot is needed, got {args.robots}")
    if args.out:
        cli_args.check_output_file(args.out, what="--out", extensions=cli_args.IMAGE_EXTENSIONS)
    spec = load_field_spec(args.field)
    try:
        plan = plan_field(spec, robots=args.robots)
    except ScenarioError as exc:
        raise ScenarioError(f"{args.field}: {exc}") from None
    if args.out:
        from agritwin.fleet.draw import draw_plan

        write_image_atomic(args.out, draw_plan(plan))
    if args.json:
        print(plan_json(plan), end="")
        return 0
    crop_rows = len({p.crop_row for p in plan.pieces})
    print(f"{spec.name}: {crop_rows} crop rows in {len(plan.pieces)} pieces over {len(plan.cells)} cells, "
          f"{args.robots} robot{'s' if args.robots > 1 else ''}")
    for k, route in enumerate(plan.routes):
        print(f"  r{k + 1}: {len(route.passes)} rows, {route.row_length_m:.1f} m of rows + "
              f"{route.turn_length_m:.1f} m of turns = {route.path_length_m:.1f} m")
    print(f"makespan {plan.makespan_m:.1f} m, total {plan.total_m:.1f} m (total/N {plan.total_m / args.robots:.1f} m)"
          + (f" -> {args.out}" if args.out else ""))
    return 0
