# About one hectare: 130 rows of 100 m, 0.75 m apart (97.5 m across), with 4 m headlands.
name: hectare
perimeter: [[-4.0, -4.0], [104.0, -4.0], [104.0, 101.5], [-4.0, 101.5]]
origin_wgs84: {lat_deg: 47.4, lon_deg: 8.55, alt_m: 400.0}
crop: maize
headland_width_m: 4.0
rows:
  direction_deg: 0
  start: [0.0, 0.0]
  spacing_m: 0.75
  count: 130
  length_m: 100.0
weeds:
  density_per_m2: 1.0
