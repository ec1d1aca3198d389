name: kitti-day-0926
description: >
  The light of KITTI's 2011-09-26 recordings (Karlsruhe city and residential streets, late-September
  midday sun): the day of the thesis's training drives 0048, 0091, 0106 and of test drives 0059, 0093,
  0095. City-and-residential layouts drawn per district; the stand-ins of those drives extend it.
drive: {speed: [7.0, 11.0]}
street:
  bend: [0.0005, 0.003]
  lanes_per_direction: 1
  lane_width: [2.9, 3.4]
  parking: 0.7
  sidewalk_width: [2.0, 4.5]
  verge_width: [1.0, 3.5]
  side_street: [0.08, 0.2]
  paved_frontage: [0.1, 0.7]
buildings:
  frontage: [0.45, 1.0]
  floors: [2, 6]
  setback: [0.0, 6.0]
  gabled_roof: [0.05, 0.8]
  shop_front: [0.0, 0.6]
traffic:
  bus: 0.02
  parked_per_100m: [3, 10]
  moving_per_100m: [0.5, 3.0]
  ego_lane_per_100m: 0.8
people:
  pedestrians_per_100m: [1, 6]
  cyclists_per_100m: [0.3, 1.0]
vegetation:
  trees_per_100m: [6, 14]
  tree_height: [7, 14]
  hedges_per_100m: [2, 8]
  background_trees_per_100m: [4, 10]
clutter:
  lamps_per_100m: [2, 4]
  signs_per_100m: [1, 2]
  objects_per_100m: [1, 4]
  fence: 0.2
lighting:
  sun_elevation_deg: [35, 45]
  sun_intensity: [2.4, 3.0]
  ambient: [0.55, 0.7]
  overcast: [0.0, 0.25]
  red_gain: [0.98, 1.03]
  blue_gain: [0.97, 1.02]
  exposure: [1.0, 1.5]
  visibility: [400, 1200]
camera: {noise: [0.002, 0.006], blur_sigma: [0.5, 0.75]}
