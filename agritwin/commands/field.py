"""`agritwin field FIELD.yaml --out map.png`: draw the ground truth of a field; optionally export it as JSON."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from agritwin import cli_args
from agritwin.atomic import write_image_atomic, write_text_atomic


def register(sub) -> None:
    p = sub.add_parser("field", help="draw a top-down map of a field's ground truth")
    p.add_argument("field", type=Path, help="a field file (e.g. assets/fields/demo-6rows.yaml)")
    p.add_argument("--out", type=Path, default=Path("field.png"), help="map image to write (PNG)")
    p.add_argument("--seed", type=cli_args.seed, default=0, help="generator seed (default 0)")
    p.add_argument("--truth", type=Path, help="also write the ground truth (rows, plants, weeds) as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    from agritwin.scenario import load_field_spec
    from agritwin.sim.field import KIND_BROAD, KIND_CROP, KIND_NARROW, build_field
    from agritwin.viz.field_map import COLOURS_BGR, draw_field_map, legend

    cli_args.check_output_file(args.out, what="--out", extensions=cli_args.IMAGE_EXTENSIONS)
    if args.truth:
        cli_args.check_output_file(args.truth, what="--truth")
    spec = load_field_spec(args.field)
    field = build_field(spec, rng=np.random.default_rng(args.seed), seed=args.seed)
    canvas = draw_field_map(field)
    counts = np.bincount(field.plants.kind, minlength=3)
    legend(canvas.image, [
        (f"crop ({counts[KIND_CROP]})", COLOURS_BGR[KIND_CROP]),
        (f"broad-leaf weeds ({counts[KIND_BROAD]})", COLOURS_BGR[KIND_BROAD]),
        (f"narrow-leaf weeds ({counts[KIND_NARROW]})", COLOURS_BGR[KIND_NARROW]),
    ])
    write_image_atomic(args.out, canvas.image)
    print(f"{spec.name}: {len(field.rows)} rows, {counts[KIND_CROP]} crop plants, "
          f"{counts[KIND_BROAD]} broad + {counts[KIND_NARROW]} narrow weeds -> {args.out}")
    if args.truth:
        write_text_atomic(args.truth, json.dumps(field.truth_dict()))
        print(f"ground truth -> {args.truth}")
    return 0
