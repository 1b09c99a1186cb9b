# A non-convex field with a pond and a pylon: 24 maize rows of 40 m, 0.75 m apart. The perimeter has a notch in
# its north edge whose headland cuts the top rows in two; the pond and the pylon (each with a headland-wide margin)
# cut the rows that pass them. Nothing grows inside the obstacles. `rows: {fill: true}` (e.g. as a scenario
# override) makes the coverage planner fill the whole field minus headlands and obstacles instead.
name: pond-field
perimeter: [[-4.0, -4.0], [44.0, -4.0], [44.0, 22.0], [26.0, 22.0], [22.0, 18.5], [18.0, 22.0], [-4.0, 22.0]]
origin_wgs84: {lat_deg: 47.3990, lon_deg: 8.5470, alt_m: 412.0}
crop: maize
headland_width_m: 3.0
obstacles:
  - [[14.5, 8.0], [13.77, 9.77], [12.0, 10.5], [10.23, 9.77], [9.5, 8.0], [10.23, 6.23], [12.0, 5.5], [13.77, 6.23]]  # pond
  - [[31.5, 2.5], [32.5, 2.5], [32.5, 3.5], [31.5, 3.5]]   # pylon footing
rows:
  direction_deg: 0
  start: [0.0, 0.0]
  spacing_m: 0.75
  count: 24
  length_m: 40.0
  shape: straight
plants:
  spacing_m: 0.25
weeds:
  density_per_m2: 0.5
