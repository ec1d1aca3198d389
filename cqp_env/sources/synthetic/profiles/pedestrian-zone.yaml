name: pedestrian-zone
description: >
  Pedestrian zone of a city centre (like KITTI drive_0071): one slow shared lane without markings,
  wide paved walks full of walking and standing people and cyclists, few cars, many street furniture
  items, shops; low warm sun with a colour cast and strong contrast.
drive: {speed: 5.0, lateral_wobble: 0.3}
street:
  bend: [0.001, 0.003]
  lanes_per_direction: 1
  lane_width: [2.6, 3.0]
  lane_markings: false
  parking: 0.0
  kerb_height: 0.03
  sidewalk_width: [6.0, 9.0]
  verge_width: 0.0
  side_street: 0.15
  paved_frontage: 1.0
buildings:
  frontage: [0.9, 1.0]
  floors: [3, 5]
  setback: [0.0, 0.5]
  shop_front: 0.9
  brightness: [0.55, 0.9]
traffic:
  parked_per_100m: 0
  moving_per_100m: [0.0, 0.5]
  ego_lane_per_100m: 0.2
people:
  pedestrians_per_100m: [25, 40]
  group_probability: 0.5
  group_size: [2, 5]
  standing: 0.35
  cyclists_per_100m: [3, 5]
vegetation:
  trees_per_100m: [1, 3]
  tree_height: [4, 8]
  hedges_per_100m: 0
clutter:
  lamps_per_100m: 5
  signs_per_100m: 2
  objects_per_100m: [5, 8]
lighting:
  sun_elevation_deg: [10, 20]
  sun_intensity: [2.8, 3.4]
  ambient: [0.8, 1.1]
  overcast: 0.0
  red_gain: [1.1, 1.18]
  blue_gain: [0.8, 0.88]
  exposure: [1.6, 1.8]
camera:
  noise: 0.018
