extends: pedestrian-zone
name: drive-0071
description: "Stand-in of test drive 2011_09_29_drive_0071 — a pedestrian zone on another day, in low warm evening light."
camera: {noise: [0.002, 0.006], blur_sigma: [0.5, 0.75]}
vegetation: {trees_per_100m: [8, 12], tree_height: [8, 13]}
