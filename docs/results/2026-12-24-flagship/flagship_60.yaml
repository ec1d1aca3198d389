name: flagship_60
description: vehicle-dense urban drive, then a pedestrian zone (abrupt switch)
segments:
- name: drive_0093
  source: kitti:2011_09_26_drive_0093
  stand_in: synthetic:drive-0093
  frames: 60
  seed: 93
- name: drive_0071
  source: kitti:2011_09_29_drive_0071
  stand_in: synthetic:drive-0071
  frames: 60
  seed: 71
env:
  B: 10
  gradient: autodiff
  iterations: 25
  loss: tuned
learners:
- frozen
- adagrad
- adagrad-reset:lr=0.0418843,delta=0.000235872,v=19
- partial
seeds:
- 0
metrics:
- accuracy
- macro_precision
- macro_recall
- macro_accuracy
- macro_f1
- recovery
recovery_frames: 50
