"""The `searched` protocol: each method's best common pairwise weight (unit unaries) from a grid, chosen by mean
macro F1 over training-range worlds of the training drives' stand-ins."""
from __future__ import annotations

import math

import numpy as np

GRID = tuple(2.0 ** -k for k in range(-1, 9))  # pairwise weight 2 … 1/256; unary-to-pairwise ratio = 1 / weight


def best_weight(f1_by_weight: dict) -> float:
    """The weight of the highest mean F1 (`{weight: [F1 per world]}`); ties go to the weight nearest unit Θ,
    so a method indifferent to the weight (the unary argmax) keeps the thesis's Θ = 1."""
    if not f1_by_weight:
        raise ValueError("grid search: no weights were scored")
    means = {float(w): float(np.nanmean(v)) if np.isfinite(v).any() else -math.inf
             for w, v in ((w, np.asarray(values, dtype=np.float64)) for w, values in f1_by_weight.items())}
    top = max(means.values())
    tied = [w for w, mean in means.items() if mean >= top - 1e-12]
    return min(tied, key=lambda w: (abs(math.log(w)), -w))


def weight_text(weight: float) -> str:
    """A grid weight as the Chapter 3 docs write it: 2, 1, 1/2, …, 1/256."""
    return f"{weight:g}" if weight >= 1 else f"1/{round(1 / weight)}"
