extends: urban-traffic
name: drive-0095
description: "Stand-in of test drive 2011_09_26_drive_0095 — denser vehicles than 0093, parked rows and queues; the training day's light."
traffic: {parked_per_100m: [11, 14], moving_per_100m: [5, 8], ego_lane_per_100m: 2.5}
lighting: {sun_elevation_deg: [35, 45], sun_intensity: [2.4, 3.0], ambient: [0.55, 0.7], overcast: [0.0, 0.25], exposure: [1.0, 1.5], visibility: [400, 1200]}
camera: {noise: [0.002, 0.006], blur_sigma: [0.5, 0.75]}
street: {verge_width: [1.5, 3.0], paved_frontage: 0.4}
vegetation: {trees_per_100m: [10, 16], tree_height: [9, 15], hedges_per_100m: [3, 6]}
