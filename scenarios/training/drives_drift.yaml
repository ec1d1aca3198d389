# Loss tuning (`cqp-env tune-loss`, §4.4.1): the training stand-in of drive_0091 (where the thesis tuned
# its loss), then the same street type at dusk, then drive_0106 under overcast sky, on training worlds,
# so that the tuning sees the light change the test drives differ by, without seeing a test drive.
name: training_drives_drift
description: training stand-in 0091 -> 0091 at dusk 0.6 -> 0106 overcast 0.5 on training worlds
segments:
  - {name: drive_0091, source: "synthetic:drive-0091", frames: 12, seed: 0}
  - {name: drive_0091_dusk, source: "synthetic:drive-0091?shift=dusk:0.6", frames: 12, seed: 1}
  - {name: drive_0106_overcast, source: "synthetic:drive-0106?shift=overcast:0.5", frames: 12, seed: 2}
env: {B: 5, gradient: autodiff, iterations: 25}
worlds: training
learners: [adagrad-reset]
seeds: [10, 11, 12, 13, 14, 15, 16, 17]
metrics: [accuracy, macro_f1, recovery]
recovery_frames: 12
