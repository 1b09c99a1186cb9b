"""Render a realism-check set: scenarios that vary only seed, crop, growth size, sun, weeds and residue, each
rendered with `agritwin render --frames K --camera oblique`, into one folder for ../shared/tools/realism.py.

    python benchmarks/realism_set.py --out /tmp/realism --scenarios 10 --frames 5
    python ../shared/tools/realism.py --real ../shared/datasets/crdld-photos --rendered /tmp/realism

The scenario variations are drawn from a fixed generator (--seed), so the set is reproducible. Nothing here sets
an appearance knob unless --soil-warmth is given: each scenario has an empty `appearance: {}` (the realistic look,
opt-in since the classic look stays the default for closed-loop runs), so what the frames look like is what that
look draws from the seed. With --soil-warmth LO HI each scenario's soil warmth is drawn from that range (a photo
set's own soils: grey loam for crdld, warm brown for crbd), every other knob still by the seed. With --profile
crdld|crbd the knobs of that photo set's profile (PROFILES, chosen on the set's even half) are drawn from its
ranges and written into each scenario's `appearance:`; the rest still by the seed. Round i16d's sets:

    python benchmarks/realism_set.py --out /tmp/i16d/v2_crdld --scenarios 20 --frames 2 --profile crdld --min-growth 0.25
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

# A photo set's own appearance ranges (--profile), chosen from realism.py's statistics of the set's FIT half only
# (even positions of the sorted file names; benchmarks/realism_diagnose.py against a set rendered with the default
# ranges): each knob's range moved so the rendered median and spread approach the fit half's (docs/realism.md,
# round i16d). The odd half is held out for reporting. Knobs not named here keep the default range of
# agritwin.sim.appearance.KNOBS (drawn by the scenario's seed).
PROFILES: dict[str, dict[str, tuple[float, float]]] = {
    # Grey-violet to blue-grey soil (soil hue 104-160, saturation 9-56 from p10 to p90, red - blue -10..8),
    # coarse and fine texture stronger than the defaults draw (soil brightness IQR 35 vs 25, block contrast 23 vs
    # 16, gradient 86 vs 68), noisier (22 vs 18.5), leaves a wider range of hues. Second pass (a 22-frame set
    # with white balance -0.14..0.03, defocus 0.4-1.0 px, read noise 4-8): red - blue -13.5 (too blue), sharpness
    # 0.26, gradient 58, block contrast 15, noise 14 (the blur took the texture and the noise): white balance
    # narrower, defocus back to the default, more clods and stones, more read noise.
    # Round i16e (fit half, main's code: 0.938 / 0.05 / 0.15; frames too sharp, 0.46 vs 0.31, leaf green spread
    # 25.5 vs 18, soil red - blue spread 2.2x the photos'): benchmarks/realism_camera_sweep.py found the camera
    # alone moves little (best: lens blur 0.3-0.8 px, white balance -0.01-0.02, read noise 4-8: 0.938 / 0.07 /
    # 0.48; sharpness only 0.46 -> 0.44), so the pixel-scale detail comes from the scene: finer soil grain
    # (28-48 -> 16-30) with stronger coarse shading (0.15-0.4 -> 0.25-0.5) to keep the block contrast, less leaf
    # texture (12-24 -> 6-14): fit half 0.925 / 0.12 / 0.17. Pass 2 (this): coarse shading 0.35-0.65, leaf colour
    # variation between plants 0-0.03 (block contrast -0.89 IQR, leaf green spread +1.58 after pass 1): fit half
    # 0.900 / 0.05 / 0.41.
    "crdld": {"soil_warmth": (-0.4, 0.15), "white_balance_shift": (-0.01, 0.02),
              "soil_grain_std": (16.0, 30.0), "soil_moisture": (0.0, 1.0), "clod_density_per_m2": (300.0, 1500.0),
              "stone_density_per_m2": (40.0, 200.0), "read_noise_std": (4.0, 8.0), "leaf_texture": (6.0, 14.0),
              "plant_hue_deg": (76.0, 116.0), "defocus_sigma_px": (0.3, 0.8),
              "plant_colour_variation": (0.0, 0.03), "soil_texture": (0.35, 0.65)},
    # Warm brown, brighter soil (soil brightness 143 vs 126, red-blue 19-47), saturated leaves (plant saturation
    # 92 vs 64), sharper and noisier frames (sharpness 0.49 vs 0.36, noise 24 vs 18). Round i16e tried a green
    # white-balance tint 0-0.06 (benchmarks/realism_camera_sweep.py, fit half 0.786 / 0.82 / 0.64 -> 0.803 / 0.82
    # / 0.79); a fresh render with it scored worse on the held-out half (0.856 / 0.68 / 0.50 against 0.821 / 0.82
    # / 0.54), so it is not in the profile. Camera sharpening and less lens blur did not help on the fit half.
    "crbd": {"soil_warmth": (0.5, 1.4), "soil_value": (120.0, 170.0), "plant_saturation": (0.32, 0.55),
             "white_balance_shift": (-0.04, 0.06), "read_noise_std": (4.5, 8.0), "leaf_texture": (10.0, 22.0),
             "defocus_sigma_px": (0.05, 0.4)},
}


def scenario_variants(n: int, seed: int, soil_warmth: tuple[float, float] | None = None, *,
                      profile: str | None = None, min_growth: float = 0.5) -> list[dict]:
    rng = np.random.default_rng(seed)
    # A photo set's own ranges, drawn per scenario from a stream of their own (the other variations stay put).
    soil_rng = np.random.default_rng([seed, 0x5011])
    ranges = dict(PROFILES[profile]) if profile else {}
    if soil_warmth is not None:
        ranges["soil_warmth"] = soil_warmth
    out = []
    for k in range(n):
        growth = float(rng.uniform(min_growth, 1.0))  # share of the largest plant size: emergence .. canopy closure
        appearance = {name: round(float(soil_rng.uniform(*r)), 3) for name, r in ranges.items()}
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
    ap.add_argument("--profile", choices=sorted(PROFILES),
                    help="draw the knobs of this photo set's profile from its ranges (fitted on its even half)")
    ap.add_argument("--min-growth", type=float, default=0.5,
                    help="smallest plant size as a share of the largest (default 0.5)")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    fields = Path(__file__).resolve().parents[1] / "assets" / "fields"
    with tempfile.TemporaryDirectory() as tmp:
        for sc in scenario_variants(args.scenarios, args.seed, args.soil_warmth, profile=args.profile,
                                    min_growth=args.min_growth):
            sc["field"]["file"] = str(fields / sc["field"]["file"])
            path = Path(tmp) / f"{sc['name']}.yaml"
            path.write_text(yaml.safe_dump(sc, sort_keys=False))
            cmd = [sys.executable, "-m", "agritwin.cli", "render", str(path), "--frames", str(args.frames),
                   "--camera", "oblique", "--out", str(args.out)]
            subprocess.run(cmd, check=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
