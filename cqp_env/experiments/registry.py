"""The registered experiments (name -> module) and the pages kept as records of an older world or pipeline."""
from __future__ import annotations

import difflib

from cqp_env.experiments import (camera_bounds, dusk_headroom, flagship, headroom, learners_switch,
                                  profile_shares, real_classifiers, world_agreement, world_regression, world_vs_kitti)

EXPERIMENTS = {
    "learners": learners_switch,
    "flagship": flagship,
    "headroom": headroom,
    "dusk-headroom": dusk_headroom,
    "real-classifiers": real_classifiers,
    "world-agreement": world_agreement,
    "camera-bounds": camera_bounds,
    "world-vs-kitti": world_vs_kitti,
    "profile-shares": profile_shares,
    "world-regression": world_regression,
}

# the last commit that holds the scripts removed once their pages became records (`git show GONE:benchmarks/…`)
GONE = "121ceea"  # the studies
TIMINGS_GONE = "7253568"  # the old timing scripts
GONE_INSTRUMENT = "bdb8ff6"  # the world-versus-KITTI instrument's scripts

# name -> (page, what it records, the command that wrote it): a study of an older world or pipeline version, or a
# dated measurement, kept as it was and never regenerated (docs/experiments.md "Records")
RECORDS = {
    "standin-calibration": ("docs/results/standin_calibration.md",
                            "the stand-ins' steps to the world frozen before its calibration against KITTI",
                            f"calibrate_standins.py's first version (now experiment world-vs-kitti; gone after {GONE_INSTRUMENT})"),
    "image-classifiers-2026-12-13": ("docs/results/image_classifiers.md",
                                     "the models shipped before the retraining, on held-out profiles",
                                     f"benchmarks/eval_image_classifiers.py --every 4 (gone after {GONE})"),
    "leaderboard-2026-12-15": ("docs/results/2026-12-15-leaderboard.md", "the leaderboard on world version 1",
                               "cqp-env sweep, oracle and leaderboard on world version 1"),
    "world-calibration-2026-12-18": ("docs/results/2026-12-18-world-calibration.md",
                                     "the world calibrated against real KITTI, knobs K1–K3, attempts 1–3",
                                     "calibrate_standins.py, camera_bounds.py and world_agreement.py, now experiments "
                                     "world-vs-kitti, camera-bounds and world-agreement"),
    "world-calibration-2026-12-24": ("docs/results/2026-12-24-world-calibration.md",
                                     "the world calibrated further (K4, K5), attempts 5–9, the classifiers retrained",
                                     "calibrate_standins.py, camera_bounds.py --light and world_agreement.py, now "
                                     "experiments world-vs-kitti, camera-bounds and world-agreement"),
    "freeze-2026-12-24": ("docs/results/2026-12-24-freeze.md",
                          "what the evaluation runs ran: code, world, models, losses, tuned specs",
                          "benchmarks/freeze_record.py --out docs/results/2026-12-24-freeze.json"),
    "tuned-loss-heldout-2026-12-15": ("docs/loss_tuning.md", "the tuned loss against thesis and the frozen Θ on held-out "
                                      "training worlds of world version 1",
                                      f"benchmarks/tuned_loss_heldout.py --seeds 20-23 (gone after {GONE})"),
    "loss-alignment-2026-12-15": ("docs/results/loss_alignment.md",
                                  "each loss term against accuracy: random problems, world version 1's stand-ins",
                                  f"benchmarks/loss_alignment.py --part … (gone after {GONE})"),
    "dusk-ladder-2026-12-15": ("docs/domain_shift.md", "the dusk ladder's headroom and recovery on world version 1",
                               f"cqp-env sweep and oracle per rung, benchmarks/ladder_plot.py (gone after {GONE})"),
    "laser-references-2026-12-13": ("docs/perception_laser.md", "reference labels and laser groups against the "
                                    "truth of world version 1 (now: cqp-env oracle's signal quality)",
                                    f"benchmarks/eval_references.py --every 4 (gone after {GONE})"),
    "real-fcn-choice-2026-12-18": ("docs/kitti_real.md", "which FCN real frames use: leave one training sequence out",
                                   f"benchmarks/real_fcn_loso.py --epochs 60 (gone after {GONE})"),
    "flagship-2026-12-24": ("docs/results/2026-12-24-flagship/flagship.md",
                            "the flagship's tables as printed before verdicts (its data: experiment flagship)",
                            "benchmarks/flagship.py, now experiment flagship"),
    "realtime-profile-2026-12-25": ("docs/results/2026-12-25-realtime-profile.md", "per-stage profile of real and "
                                    "world frames, quiet and with a second job (again: benchmarks/realtime_profile.py)",
                                    f"benchmarks/bench_realtime.py --passes 3 (gone after {TIMINGS_GONE})"),
    "solver-speed-2026-12-15": ("docs/results/solver_speed.md", "the solvers' times, m = 50 to 3200 (now: the "
                                "timing suite's solver)", f"benchmarks/bench_solvers.py (gone after {TIMINGS_GONE})"),
    "gradient-speed-2026-12-15": ("docs/results/gradient_speed.md", "the loss gradient's time, both laser "
                                  "configurations (now: the timing suite's loss_gradient)",
                                  f"benchmarks/bench_gradient.py --seeds 3 (gone after {TIMINGS_GONE})"),
    "env-speed-2026-12-15": ("docs/results/env_speed.md", "one Algorithm-6 frame and env steps/s (now: the timing "
                             "suite's env_frame)", f"benchmarks/bench_env.py --quick (gone after {TIMINGS_GONE})"),
    "synthetic-speed-2026-12-13": ("docs/results/synthetic_speed.md", "synth with 1 and 2 workers, its memory "
                                   "(now: the timing suite's render_simulated_frame)",
                                   f"benchmarks/bench_synthetic.py --frames 30 (gone after {TIMINGS_GONE})"),
    "perception-speed-2026-12-15": ("docs/results/perception_speed.md", "prepare_frame's stages against scikit-image's "
                                    "SLIC (now: the timing suite's prepare_frame)",
                                    f"benchmarks/bench_prepare.py --passes 10 (gone after {TIMINGS_GONE})"),
    "oracle-cost-2026-12-24": ("docs/results/oracle_cost.md", "the oracle's cost on problems and simulated frames "
                               "(now: the timing suite's oracle_fit)",
                               f"benchmarks/bench_oracle.py (gone after {TIMINGS_GONE})"),
}


def experiment(name: str):
    """The module of a registered experiment; an unknown name is an error naming the closest one."""
    if name in EXPERIMENTS:
        return EXPERIMENTS[name]
    if name in RECORDS:
        page, what, command = RECORDS[name]
        raise ValueError(f"{name} is a record ({page}: {what}; written by {command}); records are kept as written, "
                         "not rerun")
    close = difflib.get_close_matches(name, [*EXPERIMENTS, *RECORDS], n=1)
    hint = f"; did you mean {close[0]}?" if close else f"; registered: {', '.join(EXPERIMENTS)}"
    raise ValueError(f"unknown experiment {name!r}{hint} (`cqp-env experiment --list`)")


def listing() -> list:
    """One line per experiment and record: name, page, summary."""
    rows = ([(name, module.PAGE, module.SUMMARY) for name, module in EXPERIMENTS.items()] +
            [(name, page, f"record: {what}") for name, (page, what, _) in RECORDS.items()])
    name_width, page_width = (max(len(row[i]) for row in rows) for i in (0, 1))
    return [f"{name:<{name_width}}  {page:<{page_width}}  {summary}" for name, page, summary in rows]
