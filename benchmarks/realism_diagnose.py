"""Which statistics give rendered frames away: realism.py's statistics one by one.

    python benchmarks/realism_diagnose.py --real PHOTOS --rendered FRAMES [--tool ../shared/tools/realism.py]
    python benchmarks/realism_diagnose.py --real PHOTOS --rendered AFTER --before BEFORE    # before/after table

Per statistic: the real and rendered medians and IQRs, the median gap and the spread ratio (rendered IQR / real
IQR), the two-sample accuracy of that statistic alone, and the accuracy of all the others without it (how much the
classifier leans on it). Uses realism.py's own feature and test functions, so the figures are that tool's.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path

import numpy as np

DEFAULT_TOOL = Path(__file__).resolve().parents[2] / "shared" / "tools" / "realism.py"


def load_tool(path: Path):
    spec = importlib.util.spec_from_file_location("realism_tool", path)
    if spec is None or spec.loader is None or not path.is_file():
        raise SystemExit(f"realism tool not found: {path}")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def table(tool, real: np.ndarray, rend: np.ndarray) -> list[dict]:
    rows = []
    for i, name in enumerate(tool.FEATURES):
        r, q = real[:, i], rend[:, i]
        r_iqr, q_iqr = tool._iqr(r), tool._iqr(q)
        spread = r_iqr or (abs(float(np.median(r))) * 0.1 + 1e-6)
        alone = tool.two_sample_accuracy(real[:, [i]], rend[:, [i]])[0] if r_iqr > 0 or q_iqr > 0 else 0.5
        rest = [j for j in range(real.shape[1]) if j != i]
        without = tool.two_sample_accuracy(real[:, rest], rend[:, rest])[0]
        rows.append({"feature": name, "real": float(np.median(r)), "rendered": float(np.median(q)),
                     "gap_iqr": (float(np.median(q)) - float(np.median(r))) / spread,
                     "spread_ratio": q_iqr / spread, "alone": alone, "without": without})
    return rows


def before_after(tool, real: np.ndarray, before: np.ndarray, after: np.ndarray) -> int:
    rows_b, rows_a = table(tool, real, before), table(tool, real, after)
    print("| statistic | real | before (gap, spread ratio) | after (gap, spread ratio) |")
    print("|---|---|---|---|")
    for b, a in zip(rows_b, rows_a):
        print(f"| {b['feature']} | {b['real']:.3g} | "
              f"{b['rendered']:.3g} ({b['gap_iqr']:+.2f}, {b['spread_ratio']:.2f}) | "
              f"{a['rendered']:.3g} ({a['gap_iqr']:+.2f}, {a['spread_ratio']:.2f}) |")
    for name, rend in (("before", before), ("after", after)):
        acc = tool.two_sample_accuracy(real, rend)[0]
        precision, recall = tool.precision_recall(real, rend)
        print(f"{name}: {len(real)} real, {len(rend)} rendered: two-sample accuracy {acc:.3f}, precision "
              f"{precision:.2f}, recall {recall:.2f}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--real", type=Path, required=True)
    ap.add_argument("--rendered", type=Path, required=True)
    ap.add_argument("--tool", type=Path, default=DEFAULT_TOOL)
    ap.add_argument("--before", type=Path, help="frames of the previous look: print a before/after table instead")
    args = ap.parse_args(argv)
    tool = load_tool(args.tool)
    real = np.array([tool.features(tool.load(p)) for p in tool.image_paths(args.real)])
    rend = np.array([tool.features(tool.load(p)) for p in tool.image_paths(args.rendered)])
    if args.before is not None:
        before = np.array([tool.features(tool.load(p)) for p in tool.image_paths(args.before)])
        return before_after(tool, real, before, rend)
    acc = tool.two_sample_accuracy(real, rend)[0]
    precision, recall = tool.precision_recall(real, rend)
    print(f"| statistic | real | rendered | gap (IQRs) | spread ratio | accuracy alone | all but it |")
    print("|---|---|---|---|---|---|---|")
    for r in sorted(table(tool, real, rend), key=lambda r: -r["alone"]):
        print(f"| {r['feature']} | {r['real']:.3f} | {r['rendered']:.3f} | {r['gap_iqr']:+.2f} | "
              f"{r['spread_ratio']:.2f} | {r['alone']:.3f} | {r['without']:.3f} |")
    print(f"{len(real)} real, {len(rend)} rendered: two-sample accuracy {acc:.3f}, precision {precision:.2f}, "
          f"recall {recall:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
