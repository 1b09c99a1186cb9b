"""Render a realism-check set: scenarios that vary only seed, crop, growth size, sun, weeds and residue, each
rendered with `agritwin render --frames K --camera oblique`, into one folder for ../shared/tools/realism.py.

    python benchmarks/realism_set.py --out /tmp/realism --scenarios 10 --frames 5
    python ../shared/tools/realism.py --real ../shared/datasets/crdld-photos --rendered /tmp/realism

The scenario variations are drawn from a fixed generator (--seed), so the set is reproducible. Nothing here sets
an appearance knob unless --soil-warmth is given: each scenario has an empty `appearance: {}` (the realistic look,
opt-in since the classic look stays the default for closed-loop runs), so what the frames look like is what that
look draws from the seed. With --soil-warmth LO HI each scenario's soil warmth is drawn from that range (a photo
set's own soils: grey loam for crdld, warm brown for crbd), every other knob still by the seed.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

CROPS = ("maize", "soybean", "sunflower", "sugar_beet")


def scenario_variants(n: int, seed: int, soil_warmth: tuple[float, float] | None = None) -> list[dict]:
    rng = np.random.default_rng(seed)
    # A photo set's own soil range, drawn per scenario from a stream of its own (the other variations stay put).
    soil_rng = np.random.default_rng([seed, 0x5011])
    out = []
    for k in range(n):
        growth = float(rng.uniform(0.5, 1.0))  # share of the largest plant size: emergence .. near canopy closure
        appearance = {} if soil_warmth is None else {"soil_warmth": round(float(soil_rng.uniform(*soil_warmth)), 3)}
        out.append({
            "name": f"realism{k:02d}",
            "seed": int(rng.integers(0, 2**31)),
            "duration_s": 10,
            "field": {"file": "demo-6rows.yaml", "overrides": {
                "crop": CROPS[k % len(CROPS)],
                "plants": {"radius_m": round(0.04 + 0.2 * growth, 3), "height_m": round(0.05 + 0.3 * growth, 3)},
                "weeds": {"density_per_m2": round(float(rng.choice([0.0, 1.0, 5.0, 15.0])), 1)},
                "soil": {"residue_fraction": round(float(rng.choice([0.0, 0.02, 0.1, 0.25])), 3)},
            }},
            "lighting": {"sun_elevation_deg": round(float(rng.uniform(15, 75)), 1),
                         "sun_azimuth_deg": round(float(rng.uniform(0, 359)), 1)},
            "appearance": appearance,
            "robots": [{"id": "r1", "start_row": int(rng.integers(1, 5))}],
        })
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--scenarios", type=int, default=10)
    ap.add_argument("--frames", type=int, default=5, help="frames per scenario")
    ap.add_argument("--seed", type=int, default=16)
    ap.add_argument("--soil-warmth", type=float, nargs=2, metavar=("LO", "HI"),
                    help="draw each scenario's soil_warmth from this range (a photo set's soils) instead of the "
                         "default range")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    fields = Path(__file__).resolve().parents[1] / "assets" / "fields"
    with tempfile.TemporaryDirectory() as tmp:
        for sc in scenario_variants(args.scenarios, args.seed, args.soil_warmth):
            sc["field"]["file"] = str(fields / sc["field"]["file"])
            path = Path(tmp) / f"{sc['name']}.yaml"
            path.write_text(yaml.safe_dump(sc, sort_keys=False))
            cmd = [sys.executable, "-m", "agritwin.cli", "render", str(path), "--frames", str(args.frames),
                   "--camera", "oblique", "--out", str(args.out)]
            subprocess.run(cmd, check=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
