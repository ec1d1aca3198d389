extends: kitti-day-0926
name: drive-0091
description: "Stand-in of training drive 2011_09_26_drive_0091 (also where the thesis tuned its loss) — city streets with shops, trees and traffic."
buildings: {frontage: [0.7, 1.0], shop_front: 0.5}
traffic: {moving_per_100m: [1.5, 3.5]}
people: {pedestrians_per_100m: [3, 8]}
