"""`agritwin rows IMAGE...`: detect crop rows in photos; print them, or as JSON, and draw overlays."""

from __future__ import annotations

import json
from pathlib import Path

from agritwin.errors import AgritwinError

SAMPLES_PER_ROW = 16


class ImageError(AgritwinError):
    """An image file that cannot be read."""


def register(sub) -> None:
    parser = sub.add_parser("rows", help="detect crop rows in photos (the navigation unit)")
    parser.add_argument("images", nargs="+", metavar="IMAGE", help="photos to analyse (any format OpenCV reads)")
    parser.add_argument("--json", action="store_true", help="print the rows of every image as JSON")
    parser.add_argument("--overlay", type=Path, metavar="DIR", help="write IMAGE-rows.png overlays into DIR")
    parser.add_argument("--method", choices=("grid", "pencil", "auto", "paper"), default=None,
                        help="row detector (default: RowParams' default; see docs/navigation.md)")
    parser.set_defaults(func=run)


def _read_rgb(path: Path):
    import cv2

    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR) if path.is_file() else None
    if bgr is None:
        raise ImageError(f"cannot read image {path}")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def _describe(path: Path, detection) -> dict:
    import numpy as np

    ys = np.linspace(0, detection.height_px - 1, SAMPLES_PER_ROW)
    return {
        "image": str(path),
        "width_px": detection.width_px,
        "height_px": detection.height_px,
        "confidence": round(detection.confidence, 3),
        "center_index": detection.center_index,
        "rows": [[[round(float(x), 2), round(float(y), 2)] for x, y in zip(row.x_at(ys), ys)]
                 for row in detection.rows],
    }


def run(args) -> int:
    import sys
    from dataclasses import replace

    import cv2

    from agritwin.perception.overlay import draw_overlay
    from agritwin.perception.rows import RowParams, detect_rows

    params = RowParams() if args.method is None else replace(RowParams(), method=args.method)
    if args.overlay is not None:
        args.overlay.mkdir(parents=True, exist_ok=True)
    results, failed = [], 0
    for path in (Path(p) for p in args.images):
        # An unreadable file is reported and skipped; the others are still analysed, and the exit status says so.
        try:
            rgb = _read_rgb(path)
        except ImageError as exc:
            print(f"agritwin rows: {exc}", file=sys.stderr)
            failed += 1
            continue
        detection = detect_rows(rgb, params)
        results.append(_describe(path, detection))
        if args.overlay is not None:
            out = args.overlay / f"{path.stem}-rows.png"
            cv2.imwrite(str(out), cv2.cvtColor(draw_overlay(rgb, detection), cv2.COLOR_RGB2BGR))
        if not args.json:
            d = results[-1]
            print(f"{path}: {len(d['rows'])} rows, centre row {d['center_index']}, confidence {d['confidence']:.2f}")
    if args.json and results:
        print(json.dumps(results if len(results) > 1 else results[0], indent=1))
    return 2 if failed else 0
