# scenarios/drive_0093_to_0071.yaml cut to 60 + 60 frames: the flagship switch on evaluation worlds
# The thesis's switch (§4.4, Figures 4.8/4.9): drive_0093 (mainly vehicles) then drive_0071 (a pedestrian
# zone, other lighting, another day) as one stream. KITTI raw drives are found under the KITTI root
# ($CQP_ENV_KITTI or --kitti, default data/kitti/ under the working directory) as <date>/<date>_drive_<id>_sync;
# without them each segment runs on its simulated stand-in, with a warning recorded in results.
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
env: {B: 10, gradient: autodiff, iterations: 25, loss: tuned}  # loss: thesis for Table 4.1 (docs/loss_tuning.md)
learners: [frozen, adagrad, "adagrad-reset:lr=0.0418843,delta=0.000235872,v=19", partial]
seeds: [0, 1, 2, 3, 4]
metrics: [accuracy, macro_precision, macro_recall, macro_accuracy, macro_f1, recovery]
recovery_frames: 50
