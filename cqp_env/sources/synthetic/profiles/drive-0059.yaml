extends: kitti-day-0926
name: drive-0059
description: "Stand-in of test drive 2011_09_26_drive_0059 (Chapter 3) — city streets of the training day, a busy centre between tall facades (deep shadows): more traffic, pedestrians and cyclists on its pavements in every frame."
traffic: {parked_per_100m: [6, 10], moving_per_100m: [2, 4]}
people: {pedestrians_per_100m: [1.0, 3.0], cyclists_per_100m: [0.3, 0.6]}
buildings: {frontage: [0.95, 1.0], floors: [5, 7], setback: [0.0, 1.0]}
street: {sidewalk_width: [2.0, 3.0], verge_width: 0.0, paved_frontage: 1.0}
vegetation: {trees_per_100m: [10, 16], tree_height: [9, 15], hedges_per_100m: 0, background_trees_per_100m: 0}
