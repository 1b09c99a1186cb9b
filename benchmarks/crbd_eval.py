"""Mean CRDA of `detect_rows` on the CRBD training photos (per class and overall).

Usage: .venv/bin/python benchmarks/crbd_eval.py [--datasets DIR] [--per-image]
The data set is found through AGRITWIN_DATASETS (default: ../shared/datasets from the repository root); it is read
in place, never copied. The score is the CRBD's CRDA (as in shared/tools/crda.py): three rows around the centre at
every image row with ground truth, each worth max(0, 1 − ((u_true − u) / (0.1·d_v))²), best of the ±3 row shifts.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from agritwin.perception.rows import RowParams, detect_rows  # noqa: E402

CRDA_ROWS = 3
CRDA_SIGMA = 0.1
CRDA_MAX_SHIFT = 3


def datasets_root() -> Path:
    return Path(os.environ.get("AGRITWIN_DATASETS", REPO.parent / "shared" / "datasets"))


def crda(detected: np.ndarray, gt: np.ndarray, *, width_px: int, height_px: int) -> float:
    """CRDA of a height × 3 array of detected columns against CRBD ground truth (rows v0..height−1: c_v, d_v)."""
    n = gt.shape[0]
    c, d = gt[:, 0], gt[:, 1]
    ks = np.arange(-(CRDA_ROWS - 1) // 2, (CRDA_ROWS - 1) // 2 + 1)
    u = np.asarray(detected, float)[height_px - n:, :]
    best = 0.0
    for shift in range(-CRDA_MAX_SHIFT, CRDA_MAX_SHIFT + 1):
        u_true = c[:, None] + (shift + ks[None, :]) * d[:, None] + width_px / 2
        with np.errstate(invalid="ignore"):
            score = 1 - ((u_true - u) / (CRDA_SIGMA * d[:, None])) ** 2
        score = np.where(np.isfinite(score), np.clip(score, 0, None), 0.0)
        best = max(best, score.sum() / (CRDA_ROWS * n))
    return best


def load_split(root: Path) -> list[tuple[str, str]]:
    lines = (root / "crbd-train" / "split.txt").read_text().split("\n")
    return [tuple(line.split()) for line in lines if line.strip()]


def evaluate(root: Path, params: RowParams | None = None) -> dict[str, dict[str, float]]:
    """Per-image CRDA {name: score} and class means, as {"images": {...}, "means": {...}, "classes": {...}}."""
    crbd = root / "crbd-train"
    scores, classes = {}, {}
    for name, kind in load_split(root):
        bgr = cv2.imread(str(crbd / "images" / name), cv2.IMREAD_COLOR)
        if bgr is None:
            raise SystemExit(f"crbd_eval: cannot read {crbd / 'images' / name}")
        rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        gt = np.loadtxt(crbd / "gt" / (Path(name).stem + ".crp"), ndmin=2)
        det = detect_rows(rgb, params)
        cols = det.columns_around_center(np.arange(rgb.shape[0]), count=CRDA_ROWS)
        scores[name] = crda(cols, gt, width_px=rgb.shape[1], height_px=rgb.shape[0])
        classes[name] = kind
    means = {kind: float(np.mean([s for n, s in scores.items() if classes[n] == kind]))
             for kind in sorted(set(classes.values()))}
    means["overall"] = float(np.mean(list(scores.values())))
    return {"images": scores, "classes": classes, "means": means}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--datasets", type=Path, default=None, help="data sets root (default: AGRITWIN_DATASETS)")
    parser.add_argument("--per-image", action="store_true", help="also print every photo's score")
    args = parser.parse_args()
    root = args.datasets or datasets_root()
    if not (root / "crbd-train" / "split.txt").is_file():
        print(f"crbd_eval: no CRBD at {root / 'crbd-train'}", file=sys.stderr)
        return 2
    result = evaluate(root)
    if args.per_image:
        for name, score in result["images"].items():
            print(f"{name}\t{result['classes'][name]}\t{score:.3f}")
    counts = {k: sum(1 for c in result["classes"].values() if c == k) for k in set(result["classes"].values())}
    for kind, mean in result["means"].items():
        n = len(result["images"]) if kind == "overall" else counts[kind]
        print(f"mean CRDA {kind:9s} ({n:2d} photos): {mean:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
