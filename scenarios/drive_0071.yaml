# Single-drive scenario for the thesis's test drive 0071 (Table 4.2): a pedestrian zone (high concentration of pedestrians). Reads the KITTI raw drive from
# the KITTI root ($CQP_ENV_KITTI or --kitti, default data/kitti/ under the working directory) when present, else its
# simulated stand-in (recorded in the results).
name: drive_0071
description: drive_0071, a pedestrian zone (high concentration of pedestrians)
segments:
  - name: drive_0071
    source: kitti:2011_09_29_drive_0071
    stand_in: synthetic:drive-0071
    frames: 200
    seed: 71
env: {B: 10, loss: tuned}  # loss: thesis for Table 4.1 (docs/loss_tuning.md)
learners: [frozen, adagrad, "adagrad-reset:lr=0.0418843,delta=0.000235872,v=19"]
seeds: [0]
metrics: [accuracy, macro_precision, macro_recall, macro_accuracy, macro_f1]
