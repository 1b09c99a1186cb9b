"""Choose the camera's knobs of a photo-set profile cheaply: render a realism set once, then replay only the camera.

    python benchmarks/realism_camera_sweep.py capture --out DIR --profile crdld --scenarios 20 --frames 2
    python benchmarks/realism_camera_sweep.py sweep --captured DIR --real FIT_HALF --profile crdld [--top 12]

`capture` renders the same set as benchmarks/realism_set.py (same scenarios, frames written by `agritwin render`'s
own code, run in-process) and also records, per frame, what the camera's effects got: the scene radiance before
the camera, the exposure gain, the image motion, the frame's noise generator, the camera's noise bank. `sweep`
replays agritwin.sim.camera_effects on those records with candidate ranges for the camera knobs (lens blur, JPEG,
white balance, noise, sharpening), each drawn per scenario as realism_set draws a profile, and scores every
candidate with ../shared/tools/realism.py's own statistics against the photos given (use the FIT half only: the
held-out half is for the final, freshly rendered set). The replay of the captured knobs reproduces the captured
frames byte for byte (checked at the start of every sweep), so a candidate's figures are what `agritwin render`
would give for the same scenes with those camera knobs. Knobs of the scene (soil, plants, light) are not replayed.
"""

from __future__ import annotations

import argparse
import dataclasses
import pickle
import sys
import tempfile
from pathlib import Path

import cv2
import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from realism_diagnose import DEFAULT_TOOL, load_tool  # noqa: E402
from realism_set import PROFILES, scenario_variants  # noqa: E402

# Camera knobs a sweep may move (post-scene: replaying them needs no new render).
CAMERA_KNOBS = ("defocus_sigma_px", "jpeg_quality", "white_balance_shift", "white_balance_tint", "read_noise_std",
                "shot_noise_gain", "sharpening")

# Candidate ranges per profile: every combination of one choice per knob (None: the profile's or the default
# range, as captured). Chosen by looking at the fit halves' per-statistic gaps (docs/realism.md, round i16e).
AXES: dict[str, dict[str, list[tuple[float, float] | None]]] = {
    # First pass (round i16e): lens blur, JPEG, white balance shift and tint; every candidate kept crdld's
    # precision at 0.00-0.12, and soil red - blue spread 2.2x the photos': the second pass narrows the shift.
    "crdld": {
        "defocus_sigma_px": [None, (0.3, 0.8), (0.5, 1.0)],
        "white_balance_shift": [None, (-0.01, 0.02), (0.0, 0.03), (0.01, 0.04)],
        "read_noise_std": [None, (4.0, 8.0)],
    },
    "crdld-first": {
        "defocus_sigma_px": [None, (0.3, 0.8), (0.5, 1.0)],
        "jpeg_quality": [None, (50.0, 80.0)],
        "white_balance_shift": [None, (-0.03, 0.05), (0.0, 0.08)],
        "white_balance_tint": [None, (-0.08, 0.0), (-0.12, -0.02)],
    },
    "crbd": {
        "defocus_sigma_px": [None, (0.0, 0.2)],
        "sharpening": [None, (0.0, 0.6), (0.2, 0.8), (0.4, 1.2)],
        "white_balance_tint": [None, (0.0, 0.06), (0.03, 0.10)],
        "white_balance_shift": [None, (-0.08, 0.02)],
    },
}


def candidates(profile: str) -> dict[str, dict[str, tuple[float, float]]]:
    import itertools

    axes = AXES[profile]
    out = {}
    for combo in itertools.product(*axes.values()):
        ranges = {k: r for k, r in zip(axes, combo) if r is not None}
        name = ", ".join(f"{k} {r[0]:g}-{r[1]:g}" for k, r in ranges.items()) or "as captured"
        out[name] = ranges
    return out


def shortfall(acc: float, precision: float, recall: float) -> float:
    """How far a candidate is from the acceptance (two-sample accuracy <= 0.85, precision >= 0.8, recall >= 0.6)."""
    return max(0.0, acc - 0.85) + max(0.0, 0.8 - precision) + max(0.0, 0.6 - recall)


def _scenarios(args) -> list[dict]:
    fields = Path(__file__).resolve().parents[1] / "assets" / "fields"
    out = []
    for sc in scenario_variants(args.scenarios, args.seed, profile=args.profile, min_growth=args.min_growth):
        sc["field"]["file"] = str(fields / sc["field"]["file"])
        out.append(sc)
    return out


def capture(args) -> int:
    from agritwin import cli
    from agritwin.sim import camera_effects

    args.out.mkdir(parents=True, exist_ok=True)
    records: list[dict] = []
    original = camera_effects.EffectsState.apply

    def recording_apply(self, img, gain_rgb, motion_px, *, read_noise_std, frame_rng=None):
        rng_state = None if frame_rng is None else dict(frame_rng.bit_generator.state)
        out = original(self, img, gain_rgb, motion_px, read_noise_std=read_noise_std, frame_rng=frame_rng)
        records.append({"img": np.array(img), "gain_rgb": np.array(gain_rgb, dtype=np.float64),
                        "motion_px": np.array(motion_px, dtype=float), "read_noise_std": float(read_noise_std),
                        "frame_rng_state": rng_state, "effects": dataclasses.asdict(self.effects),
                        "model": self.model, "bank": self._bank, "out": out})
        return out

    camera_effects.EffectsState.apply = recording_apply
    try:
        with tempfile.TemporaryDirectory() as tmp:
            for sc in _scenarios(args):
                path = Path(tmp) / f"{sc['name']}.yaml"
                path.write_text(yaml.safe_dump(sc, sort_keys=False))
                records.clear()
                rc = cli.main(["render", str(path), "--frames", str(args.frames), "--camera", "oblique",
                               "--out", str(args.out)])
                if rc != 0:
                    return rc
                frames = sorted(args.out.glob(f"{sc['name']}_s{sc['seed']}_*.png"))
                for rec, f in zip(records, frames):
                    rec["file"] = f.name
                with open(args.out / f"{sc['name']}.capture.pkl", "wb") as fh:
                    pickle.dump({"scenario": sc, "records": list(records)}, fh)
    finally:
        camera_effects.EffectsState.apply = original
    return 0


def replay(rec: dict, knobs: dict[str, float]) -> np.ndarray:
    """The captured frame's camera effects again with some knobs replaced (uint8 RGB)."""
    from agritwin.sim.camera_effects import CameraEffects, EffectsState

    fields = dict(rec["effects"])
    read_noise = knobs.get("read_noise_std", rec["read_noise_std"])
    for k, v in knobs.items():
        if k == "jpeg_quality":
            fields[k] = int(round(v))
        elif k in CameraEffects.__dataclass_fields__:
            fields[k] = float(v)
    state = EffectsState(rec["model"], CameraEffects(**fields), np.random.default_rng(0))
    state._bank = rec["bank"]
    frame_rng = np.random.default_rng()
    frame_rng.bit_generator.state = rec["frame_rng_state"]
    return state.apply(rec["img"], rec["gain_rgb"], rec["motion_px"], read_noise_std=read_noise, frame_rng=frame_rng)


def sweep(args) -> int:
    tool = load_tool(args.tool)
    real = np.array([tool.features(tool.load(p)) for p in tool.image_paths(args.real)])
    captures = [pickle.loads(p.read_bytes()) for p in sorted(args.captured.glob("*.capture.pkl"))]
    if not captures:
        raise SystemExit(f"no captures in {args.captured}")
    first = captures[0]["records"][0]
    if not np.array_equal(replay(first, {}), first["out"]):
        raise SystemExit("replay does not reproduce the captured frame: camera_effects changed since the capture")
    grid = candidates(args.axes or args.profile)
    shown = ("sharpness", "soil_r_minus_b", "soil_hue", "plant_val", "plant_exg_iqr", "noise")
    idx = {n: tool.FEATURES.index(n) for n in shown}
    rows = []
    for name, ranges in grid.items():
        feats = []
        for ci, cap in enumerate(captures):
            # Per scenario, one draw per knob from a stream of the candidate's own (as realism_set draws profiles).
            rng = np.random.default_rng([args.seed, ci, 0xCA3])
            knobs = {k: float(rng.uniform(*r)) for k, r in sorted(ranges.items())}
            for rec in cap["records"]:
                rgb = replay(rec, knobs) if knobs else rec["out"]
                bgr = cv2.resize(cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), tool.SIZE, interpolation=cv2.INTER_AREA)
                feats.append(tool.features(bgr))
        rend = np.array(feats)
        acc = tool.two_sample_accuracy(real, rend)[0]
        prec, rec_ = tool.precision_recall(real, rend)
        med = {n: float(np.median(rend[:, i])) for n, i in idx.items()}
        rows.append((shortfall(acc, prec, rec_), acc, prec, rec_, name, med))
        print(f"{name}: {acc:.3f} / {prec:.2f} / {rec_:.2f}", file=sys.stderr, flush=True)
    print("| candidate | shortfall | accuracy | precision | recall | " + " | ".join(idx) + " |")
    print("|---|---|---|---|---|" + "---|" * len(idx))
    for sf, acc, prec, rec_, name, med in sorted(rows, key=lambda r: (r[0], r[1]))[:args.top]:
        print(f"| {name} | {sf:.3f} | {acc:.3f} | {prec:.2f} | {rec_:.2f} | "
              + " | ".join(f"{med[n]:.3g}" for n in idx) + " |")
    rm = {n: float(np.median(real[:, i])) for n, i in idx.items()}
    print(f"real ({len(real)} photos): " + ", ".join(f"{n} {v:.3g}" for n, v in rm.items())
          + f"; {len(grid)} candidates; profile {args.profile}: {PROFILES[args.profile]}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("capture")
    c.add_argument("--out", type=Path, required=True)
    c.add_argument("--profile", choices=sorted(PROFILES), required=True)
    c.add_argument("--scenarios", type=int, default=20)
    c.add_argument("--frames", type=int, default=2)
    c.add_argument("--seed", type=int, default=16)
    c.add_argument("--min-growth", type=float, default=0.25)
    s = sub.add_parser("sweep")
    s.add_argument("--captured", type=Path, required=True)
    s.add_argument("--real", type=Path, required=True, help="the photo set's FIT half")
    s.add_argument("--profile", choices=sorted(PROFILES), required=True)
    s.add_argument("--axes", choices=sorted(AXES), help="candidate axes (default: the profile's)")
    s.add_argument("--top", type=int, default=12, help="candidates to list, best first")
    s.add_argument("--seed", type=int, default=16)
    s.add_argument("--tool", type=Path, default=DEFAULT_TOOL)
    args = ap.parse_args(argv)
    return capture(args) if args.cmd == "capture" else sweep(args)


if __name__ == "__main__":
    sys.exit(main())
