"""Table rows from per-world results: a world's frames pooled into one confusion matrix and scored; the five
drives of one run seed averaged (one replicate of §3.4's validation set); mean and Student-t 95 % interval
over run seeds, i.e. over worlds."""
from __future__ import annotations

import numpy as np

from cqp_env.core.metrics import scores
from cqp_env.reproduce.cells import MACRO, TABLE_CLASSES, interval_entry, plain
from cqp_env.reproduce.chapter3.inference import pooled_confusion

# Table 3.2's row: the macro scores, Table 3.2's own F1 (docs/design.md "The two F1s") and overall pixel accuracy
# beside the per-class binary accuracy the thesis's accuracy column is
TABLE_3_2_KEYS = dict(MACRO, f1_thesis="macro_f1_thesis", pixel_accuracy="accuracy")


def world_scores(records) -> dict:
    """Scores (metrics.scores) of a world's frames pooled."""
    return scores(pooled_confusion(records))


def seed_means(per_world: dict, key: str, run_seeds, drives) -> list:
    """Per run seed, the mean over drives of `key` in each world's scores (NaN drives, e.g. an absent class, left out)."""
    means = []
    for seed in run_seeds:
        values = np.array([per_world[(drive, seed)][key] for drive in drives], dtype=np.float64)
        means.append(float(np.nanmean(values)) if np.isfinite(values).any() else float("nan"))
    return means


def metric_row(per_world: dict, keys: dict, run_seeds, drives) -> dict:
    """{name: mean, name_interval: half-width, ...} for each `name: scores key`, plus the per-seed values the
    tables print; per drive, the mean over seeds and the values it is the mean of."""
    row, per_seed = {}, {}
    for name, key in keys.items():
        values = seed_means(per_world, key, run_seeds, drives)
        row[name], row[f"{name}_interval"] = interval_entry(values)
        per_seed[name] = plain(values)
    row["per_seed"] = per_seed
    row["per_drive"] = {drive: {name: _finite_mean([per_world[(drive, s)][key] for s in run_seeds])
                                for name, key in keys.items()} for drive in drives}
    row["per_drive_per_seed"] = {drive: {name: plain([per_world[(drive, s)][key] for s in run_seeds])
                                         for name, key in keys.items()} for drive in drives}
    return row


def macro_row(per_world: dict, run_seeds, drives) -> dict:
    """Table 3.2's row: macro precision, recall, per-class accuracy, F1, f1_thesis and pixel accuracy with intervals
    over worlds."""
    return metric_row(per_world, TABLE_3_2_KEYS, run_seeds, drives)


def class_rows(per_world: dict, run_seeds, drives) -> dict:
    """Table 3.3's rows: per class, precision, recall, accuracy and F1 with intervals over worlds."""
    return {name: metric_row(per_world, {m: f"{m}[{name}]" for m in MACRO}, run_seeds, drives)
            for name in TABLE_CLASSES}


def _finite_mean(values):
    finite = [v for v in values if np.isfinite(v)]
    return float(np.mean(finite)) if finite else None
