extends: kitti-day-0926
name: drive-0106
description: "Stand-in of training drive 2011_09_26_drive_0106 — residential: houses behind gardens, hedges, trees."
buildings: {frontage: [0.45, 0.7], floors: [2, 3], setback: [3.0, 8.0], gabled_roof: 0.8, shop_front: 0.0}
street: {paved_frontage: 0.2, verge_width: [0.8, 2.0]}
vegetation: {trees_per_100m: [5, 9], hedges_per_100m: [4, 8]}
