extends: kitti-day-0926
name: drive-0048
description: "Stand-in of training drive 2011_09_26_drive_0048 — a short city stretch, closed facades, parked cars."
buildings: {frontage: [0.8, 1.0], floors: [3, 5], gabled_roof: 0.1}
street: {paved_frontage: 0.9, verge_width: 0.0}
