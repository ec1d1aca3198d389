# Dusk severity ladder, rung 0.75 (docs/simulated-world.md, Drift overlays): the stand-in of
# drive_0093 (seed 93), then another world of the same profile under the dusk overlay at severity 0.75
# (low warm sun, dim light, long shadows; seed 94). The four rungs 0.25, 0.5, 0.75, 1.0 differ only in it.
name: dusk_ladder_075
description: drive_0093 stand-in by day, then another world of it at dusk (severity 0.75)
segments:
  - {name: day, source: "synthetic:drive-0093", frames: 60, seed: 93}
  - {name: dusk, source: "synthetic:drive-0093?shift=dusk:0.75", frames: 60, seed: 94}
env: {B: 5}
learners: [frozen, adagrad, adagrad-reset, partial]
seeds: [0]
metrics: [accuracy, macro_f1, recovery]
recovery_frames: 50
