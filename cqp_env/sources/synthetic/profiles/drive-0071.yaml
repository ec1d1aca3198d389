extends: pedestrian-zone
name: drive-0071
description: "Stand-in of test drive 2011_09_29_drive_0071 — a pedestrian zone on another day, in low warm evening light."
camera: {noise: [0.03, 0.045], blur_sigma: [0.8, 1.2]}
