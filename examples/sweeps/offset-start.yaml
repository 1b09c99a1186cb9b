# The reference for `agritwin compare`: the robot starts 10 cm off its row, at two speeds, three seeds.
scenario: straight
duration_s: 4
seeds: {start: 200, count: 3}
grid:
  robots.0.start_offset_m: [0.1]
  robots.0.speed_mps: [0.5, 1.0]
