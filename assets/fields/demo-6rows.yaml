# A small demonstration field: 6 maize rows of 20 m, 0.75 m apart, with a 3 m headland around them.
name: demo-6rows
perimeter: [[-3.5, -3.5], [23.5, -3.5], [23.5, 7.25], [-3.5, 7.25]]   # local metres (x east, y north)
origin_wgs84: {lat_deg: 47.3977, lon_deg: 8.5456, alt_m: 410.0}
crop: maize
headland_width_m: 3.0
rows:
  direction_deg: 0        # rows run along +x
  start: [0.0, 0.0]       # start of row 0, the right-most row
  spacing_m: 0.75
  count: 6
  length_m: 20.0
  shape: straight
plants:
  spacing_m: 0.25
  gap_fraction: 0.05
weeds:
  density_per_m2: 1.0
  broad_fraction: 0.5
soil:
  residue_fraction: 0.05
