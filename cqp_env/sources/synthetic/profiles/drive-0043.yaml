extends: kitti-campus-0928
name: drive-0043
description: "Stand-in of test drive 2011_09_28_drive_0043 — the campus's green edge, fields and trees."
buildings: {frontage: [0.15, 0.4]}
vegetation: {trees_per_100m: [10, 16], tree_height: [8, 15], background_trees_per_100m: [8, 14]}
