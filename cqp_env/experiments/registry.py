"""The registered experiments (name -> module) and the pages kept as records of an older world or pipeline."""
from __future__ import annotations

import difflib

from cqp_env.experiments import dusk_headroom, flagship, headroom, learners_switch, real_classifiers

EXPERIMENTS = {
    "learners": learners_switch,
    "flagship": flagship,
    "headroom": headroom,
    "dusk-headroom": dusk_headroom,
    "real-classifiers": real_classifiers,
}

# name -> (page, what it records): written by a study of an older world or pipeline version, kept as it was and
# never regenerated (docs/experiments.md "Records")
RECORDS = {
    "standin-calibration": ("docs/results/standin_calibration.md",
                            "the stand-ins' steps to the world frozen before its calibration against KITTI"),
    "image-classifiers-2026-12-13": ("docs/results/image_classifiers.md",
                                     "the models shipped before the retraining, on held-out profiles"),
    "leaderboard-2026-12-15": ("docs/results/2026-12-15-leaderboard.md", "the leaderboard on world version 1"),
    "world-calibration-2026-12-18": ("docs/results/2026-12-18-world-calibration.md",
                                     "the world calibrated against real KITTI, knobs K1–K3, attempts 1–3"),
    "world-calibration-2026-12-24": ("docs/results/2026-12-24-world-calibration.md",
                                     "the world calibrated further (K4, K5), attempts 5–9, the classifiers retrained"),
    "tuned-loss-heldout-2026-12-15": ("docs/loss_tuning.md", "the tuned loss against thesis and the frozen Θ on held-out "
                                      "training worlds of world version 1"),
    "flagship-2026-12-24": ("docs/results/2026-12-24-flagship/flagship.md",
                            "the flagship's tables as printed before verdicts (its data: experiment flagship)"),
}


def experiment(name: str):
    """The module of a registered experiment; an unknown name is an error naming the closest one."""
    if name in EXPERIMENTS:
        return EXPERIMENTS[name]
    if name in RECORDS:
        page, what = RECORDS[name]
        raise ValueError(f"{name} is a record ({page}: {what}); records are kept as written, not rerun")
    close = difflib.get_close_matches(name, [*EXPERIMENTS, *RECORDS], n=1)
    hint = f"; did you mean {close[0]}?" if close else f"; registered: {', '.join(EXPERIMENTS)}"
    raise ValueError(f"unknown experiment {name!r}{hint} (`cqp-env experiment --list`)")


def listing() -> list:
    """One line per experiment and record: name, page, summary."""
    rows = ([(name, module.PAGE, module.SUMMARY) for name, module in EXPERIMENTS.items()] +
            [(name, page, f"record: {what}") for name, (page, what) in RECORDS.items()])
    name_width, page_width = (max(len(row[i]) for row in rows) for i in (0, 1))
    return [f"{name:<{name_width}}  {page:<{page_width}}  {summary}" for name, page, summary in rows]
