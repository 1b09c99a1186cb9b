# A 2 × 2 grid × 3 seeds of a short straight-row run: 12 runs (`agritwin sweep examples/sweeps/speed-gaps.yaml --out runs/sweep`).
scenario: straight            # a shipped scenario by name, or a path (relative to this file or the current folder)
duration_s: 2
seeds: {start: 100, count: 3}
grid:
  robots.0.speed_mps: [0.5, 1.0]
  field.overrides.plants.gap_fraction: [0.0, 0.3]
