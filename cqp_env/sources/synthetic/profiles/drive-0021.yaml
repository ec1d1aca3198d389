extends: kitti-campus-0928
name: drive-0021
description: "Stand-in of test drive 2011_09_28_drive_0021 — campus road between institute buildings."
