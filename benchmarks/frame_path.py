"""The on-board frame path per control tick that takes a new frame: before (the loop, the sprayer and each one
detecting the rows on its own) and after (one FramePerception shared by both), on the same rendered frames.

    PYTHONPATH=. .venv/bin/python benchmarks/frame_path.py [--scenario scenarios/spot-spray.yaml] [--frames 30]

"before" is the calls the old code made per frame, composed here from the same functions: the loop's
camera_guidance (detect_rows, coarse guidance per row when it has a prior, refined guidance) and the spray
controller's detect_rows + row_guidance + detect_weeds. Times alternate old/new per frame, so a shared machine's
load hits both alike; report the ratio.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="scenarios/spot-spray.yaml")
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()

    from agritwin.perception.guidance import GuidanceParams, row_guidance
    from agritwin.perception.rows import detect_rows
    from agritwin.perception.weeds import detect_weeds
    from agritwin.robot.frame_perception import FramePerception
    from agritwin.runner.simrun import run_scenario
    from agritwin.scenario import load_scenario
    from agritwin.types import RowGuidance

    scenario, field = load_scenario(args.scenario)
    frames, camera, priors = [], [], []

    def grab(t_s, view):
        h = next(iter(view.harnesses.values()))
        f = view.frames.get(h.robot.robot_id)
        if f is not None and (not frames or frames[-1].stamp_s != f.stamp_s) and len(frames) < args.frames:
            frames.append(f)
            camera[:] = [h.onboard.params.camera]
            lateral, heading = h.loop.vision_correction
            priors.append(RowGuidance(lateral, heading, 1.0))
    run_scenario(scenario, field, duration_s=args.frames / 10.0 + 0.5, observer=grab)
    cam = camera[0]
    coarse = GuidanceParams(refine_on_ground=False)

    def before(frame, prior):
        d = detect_rows(frame.rgb)                               # the loop (camera_guidance)
        if len(d.rows) > 1:
            offsets = [row_guidance(replace(d, center=r), cam, params=coarse) for r in d.rows]
            seen = [(abs(g.lateral_offset_m - prior.lateral_offset_m), i) for i, g in enumerate(offsets) if g.confidence > 0]
            if seen:
                d = replace(d, center=d.rows[min(seen)[1]])
        g = row_guidance(d, cam)
        rows = detect_rows(frame.rgb)                            # the spray controller
        row_guidance(rows, cam)
        detect_weeds(frame.rgb, rows=rows)
        return g

    def after(frame, prior):
        p = FramePerception(frame, cam)
        g = p.guidance(prior=prior)
        p.guidance()
        p.weeds()
        return g

    for f, pr in zip(frames[:2], priors):                         # warm numba and caches
        assert before(f, pr) == after(f, pr)
    t_old, t_new = [], []
    for _ in range(args.repeats):
        for f, pr in zip(frames, priors):
            t0 = time.perf_counter(); before(f, pr); t1 = time.perf_counter(); after(f, pr); t2 = time.perf_counter()
            t_old.append(t1 - t0)
            t_new.append(t2 - t1)
    old, new = 1e3 * np.median(t_old), 1e3 * np.median(t_new)
    print(f"{len(frames)} frames × {args.repeats}: before {old:.2f} ms, after {new:.2f} ms per frame (median), "
          f"after/before = {new / old:.2f}")


if __name__ == "__main__":
    main()
