# Loss tuning (`cqp-env tune-loss`, §4.4.1): stand-ins of the three training drives of 2011-09-26 in turn,
# on training worlds (run seed k gives segment i the world 1000 + 10·k + i), with two abrupt switches so
# that a learning rate of zero does not win by default. Short segments keep one trial to seconds.
name: training_drives_switch
description: training stand-ins 0048 -> 0091 -> 0106 on training worlds (abrupt switches)
segments:
  - {name: drive_0048, source: "synthetic:drive-0048", frames: 12, seed: 0}
  - {name: drive_0091, source: "synthetic:drive-0091", frames: 12, seed: 1}
  - {name: drive_0106, source: "synthetic:drive-0106", frames: 12, seed: 2}
env: {B: 5, gradient: autodiff, iterations: 25}
worlds: training
learners: [adagrad-reset]
seeds: [10, 11, 12, 13, 14, 15, 16, 17]
metrics: [accuracy, macro_f1, recovery]
recovery_frames: 12
