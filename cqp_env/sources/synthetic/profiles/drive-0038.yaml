extends: kitti-campus-0928
name: drive-0038
description: "Stand-in of test drive 2011_09_28_drive_0038 — campus, more buildings and parked cars."
buildings: {frontage: [0.6, 0.9]}
traffic: {parked_per_100m: [4, 8]}
