# Recurring dusk (docs/simulated-world.md, Drift overlays): a day -> dusk -> day -> dusk -> day loop on the
# urban-traffic profile, 30 frames each. Day stretches continue one drive (seed 93) and dusk stretches
# another under the dusk overlay at severity 0.75 (seed 94), so each condition comes back as it was.
name: dusk_recurring
description: urban-traffic alternating between day and dusk (severity 0.75) every 30 frames
segments:
  - {name: day_1, source: "synthetic:drive-0093", frames: 30, seed: 93}
  - {name: dusk_1, source: "synthetic:drive-0093?shift=dusk:0.75", frames: 30, seed: 94}
  - {name: day_2, source: "synthetic:drive-0093", frames: [30, 60], seed: 93}
  - {name: dusk_2, source: "synthetic:drive-0093?shift=dusk:0.75", frames: [30, 60], seed: 94}
  - {name: day_3, source: "synthetic:drive-0093", frames: [60, 90], seed: 93}
env: {B: 5}
learners: [frozen, adagrad, adagrad-reset, partial]
seeds: [0]
metrics: [accuracy, macro_f1, recovery]
recovery_frames: 20
