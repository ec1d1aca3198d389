name: urban-traffic
description: >
  Vehicle-dense city street (like KITTI drive_0093/0095): two lanes each way, parking strips lined
  with cars, closed rows of multi-storey facades with shops, few trees, some pedestrians.
drive: {speed: 9.0}
street:
  bend: [0.0005, 0.0015]
  lanes_per_direction: 2
  lane_width: [3.0, 3.4]
  parking: 0.85
  sidewalk_width: [3.0, 4.5]
  verge_width: 0.0
  side_street: 0.2
  paved_frontage: 0.9
buildings:
  frontage: [0.85, 1.0]
  floors: [3, 6]
  setback: [0.0, 1.0]
  gabled_roof: 0.05
  shop_front: 0.6
traffic:
  bus: 0.04
  parked_per_100m: [8, 12]
  moving_per_100m: [3, 6]
  ego_lane_per_100m: 1.5
people:
  pedestrians_per_100m: [0.5, 1.5]
  cyclists_per_100m: 0.2
vegetation:
  trees_per_100m: [0.5, 2.0]
  hedges_per_100m: 0.2
clutter:
  lamps_per_100m: 3
  signs_per_100m: 3
  objects_per_100m: 3
lighting:
  sun_elevation_deg: [30, 55]
  overcast: [0.0, 0.3]
