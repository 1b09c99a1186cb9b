"""Bit-identity of the row detector's outputs across a speed change: write a fingerprint before, check after.

Usage:
  .venv/bin/python benchmarks/nav_identity.py --write /tmp/rows_before.pkl   (on the old code)
  .venv/bin/python benchmarks/nav_identity.py --check /tmp/rows_before.pkl   (on the new code; exit 1 on a change)

Frames: the perception bench's 8 synthetic 400×300 frames, every photo of crbd-train (320×240) and crdld-shared
(512×512) at its own size, and the first 16 CRDLD photos shrunk to 400×300 (as benchmarks/nav_speed.py has them).
Settings: `RowParams()` (the grid, the robot's) and `FIELD_PARAMS` (the pencil with its confidence). Compared
exactly (NaN equal to NaN): every row's polynomial, y range, line and points, the centre row, the confidence and
its features, the localization points, the excess-green image, and `row_guidance` (offset, heading, confidence,
crop ahead) on the 400×300 frames. Datasets from AGRITWIN_DATASETS (default ../shared/datasets); without them
only the synthetic frames are compared.
"""

from __future__ import annotations

import argparse
import os
import pickle
import sys
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from agritwin.bench.perception import FRAME_HEIGHT_PX, FRAME_WIDTH_PX, _frames  # noqa: E402
from agritwin.camera_model import CameraModel  # noqa: E402
from agritwin.perception.guidance import row_guidance  # noqa: E402
from agritwin.perception.rows import FIELD_PARAMS, RowParams, detect_rows  # noqa: E402

SETTINGS = {"grid": RowParams(), "field": FIELD_PARAMS}
SHRUNK_PHOTOS = 16


def _read_rgb(path: Path) -> np.ndarray | None:
    bgr = cv2.imread(str(path))
    return None if bgr is None else cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def frames() -> list[tuple[str, np.ndarray]]:
    out = [(f"bench{i}", f) for i, f in enumerate(_frames(np.random.default_rng(0), 8))]
    root = Path(os.environ.get("AGRITWIN_DATASETS", REPO.parent / "shared" / "datasets"))
    crbd = sorted((root / "crbd-train" / "images").glob("*"))
    crdld = sorted((root / "crdld-shared" / "image").glob("*.jpg"), key=lambda p: int(p.stem))
    for path in crbd + crdld:
        rgb = _read_rgb(path)
        if rgb is not None:
            out.append((path.parent.parent.name + "/" + path.name, rgb))
    for path in crdld[:SHRUNK_PHOTOS]:
        rgb = _read_rgb(path)
        if rgb is not None:
            out.append((f"{path.name}@400x300", cv2.resize(rgb, (FRAME_WIDTH_PX, FRAME_HEIGHT_PX),
                                                            interpolation=cv2.INTER_AREA)))
    return out


def fingerprint(det, guidance) -> dict[str, np.ndarray]:
    """Every output of one detection (and its guidance, or None) as named arrays."""
    fp = {"center": np.array([-1 if det.center_index is None else det.center_index]),
          "scalars": np.array([det.confidence, det.support, det.contrast, det.cover, det.agreement,
                               det.width_px, det.height_px], float),
          "strip_bounds": np.asarray(det.strip_bounds_px),
          "points": np.concatenate([np.asarray(a, float) for a in (det.points.x_px, det.points.y_px,
                                                                   det.points.strip, det.points.width_px)]),
          "n_rows": np.array([len(det.rows)])}
    if det.excess_green is not None:
        fp["excess_green"] = np.asarray(det.excess_green)
    for i, r in enumerate(det.rows):
        fp[f"row{i}"] = np.concatenate([np.asarray(r.coeffs, float).ravel(), np.asarray(r.y_range_px, float),
                                        [r.rho_px, r.theta_rad], np.asarray(r.points_xy, float).ravel(),
                                        np.asarray(r.filled_xy, float).ravel()])
    if guidance is not None:
        fp["guidance"] = np.array([guidance.lateral_offset_m, guidance.heading_error_rad, guidance.confidence,
                                   guidance.crop_ahead_m])
    return fp


def collect() -> dict[tuple[str, str], dict[str, np.ndarray]]:
    cv2.setNumThreads(1)
    camera = CameraModel(width_px=FRAME_WIDTH_PX, height_px=FRAME_HEIGHT_PX)
    out = {}
    for name, rgb in frames():
        for setting, params in SETTINGS.items():
            det = detect_rows(rgb, params)
            guided = rgb.shape[:2] == (FRAME_HEIGHT_PX, FRAME_WIDTH_PX)
            out[(name, setting)] = fingerprint(det, row_guidance(det, camera) if guided else None)
    return out


def compare(before: dict, after: dict) -> list[str]:
    problems = []
    for key in before.keys() | after.keys():
        if key not in before or key not in after:
            problems.append(f"{key}: only in {'before' if key in before else 'after'}")
            continue
        a, b = before[key], after[key]
        for field in a.keys() | b.keys():
            if field not in a or field not in b:
                problems.append(f"{key} {field}: only in {'before' if field in a else 'after'}")
            elif a[field].shape != b[field].shape or a[field].dtype != b[field].dtype:
                problems.append(f"{key} {field}: shape/dtype {a[field].shape} {a[field].dtype} -> "
                                f"{b[field].shape} {b[field].dtype}")
            elif not np.array_equal(a[field], b[field], equal_nan=a[field].dtype.kind == "f"):
                diff = np.nanmax(np.abs(a[field].astype(float) - b[field].astype(float)))
                problems.append(f"{key} {field}: differs (max |diff| {diff:.3g})")
    return sorted(problems)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--write", type=Path, help="write the fingerprint of the current code here")
    mode.add_argument("--check", type=Path, help="compare the current code with this fingerprint")
    args = parser.parse_args()
    if args.check is not None and not args.check.is_file():
        print(f"nav_identity: no fingerprint file {args.check}", file=sys.stderr)
        return 2
    now = collect()
    if args.write is not None:
        args.write.write_bytes(pickle.dumps(now))
        print(f"{len(now)} detections written to {args.write}")
        return 0
    try:
        before = pickle.loads(args.check.read_bytes())
    except (pickle.UnpicklingError, EOFError, ValueError) as exc:
        print(f"nav_identity: {args.check} is not a fingerprint file ({exc})", file=sys.stderr)
        return 2
    problems = compare(before, now)
    for line in problems[:40]:
        print(line)
    print(f"{len(now)} detections compared: {'identical' if not problems else f'{len(problems)} differences'}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
