extends: residential
name: kitti-campus-0928
description: >
  A university campus on KITTI's 2011-09-28 (the thesis's test drives 0021, 0038, 0043): large
  institute buildings set back behind lawns and trees, cyclists and walkers, few cars; another day,
  overcast, cooler light than the training day's, the roads still wet from rain.
street: {parking: 0.3, sidewalk_width: [2.5, 4.0], verge_width: [1.5, 4.0], paved_frontage: 0.3}
buildings: {frontage: [0.4, 0.8], floors: [3, 6], width: [18, 40], setback: [6.0, 14.0], gabled_roof: 0.1, brightness: [0.55, 0.85]}
traffic: {parked_per_100m: [2, 6], moving_per_100m: [0.3, 1.0]}
people: {pedestrians_per_100m: [0.5, 2.0], cyclists_per_100m: [0.3, 0.8]}
vegetation: {trees_per_100m: [8, 14], tree_height: [8, 15], hedges_per_100m: [2, 6], background_trees_per_100m: [4, 10]}
lighting:
  sun_elevation_deg: [25, 40]
  sun_intensity: [1.6, 2.4]
  ambient: [0.65, 0.85]
  overcast: [0.75, 1.0]
  red_gain: [0.88, 0.95]
  blue_gain: [1.08, 1.18]
  exposure: [0.55, 0.8]
  visibility: [300, 700]
  wet_road: [0.3, 0.7]
camera: {noise: [0.002, 0.006], blur_sigma: [0.5, 0.75]}
