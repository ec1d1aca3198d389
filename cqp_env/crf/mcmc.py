"""Gibbs sampling with simulated annealing on the CRF of Eq. 4.4a; returns the best labelling it visits.

At temperature T a node's label is drawn from p(y_i = p | neighbours) ∝ exp(score_p / T) (score: the
objective that label earns locally). One independent set (colour class) is resampled at a time, which
is a valid Gibbs sub-step since its nodes are conditionally independent given the rest. T falls
geometrically from T0 to T_end over the sweeps, both relative to the median spread (max − min) of the
nodes' local scores at the start, so that scaling Θ does not change the run. Laser groups are not used.
"""
from __future__ import annotations

import numpy as np

from cqp_env.core.classes import N_CLASSES
from cqp_env.crf.conditional import LocalScores
from cqp_env.crf.model import objective
from cqp_env.core.problem import Solution


def mcmc(problem, theta, pairwise: str = "constant", sweeps: int = 100, T0: float = 0.1,
         T_end: float = 0.01, seed: int = 0) -> Solution:
    """Annealed Gibbs sampling from the unary argmax; `seed` makes the run reproducible."""
    if int(sweeps) != sweeps or sweeps < 1:
        raise ValueError(f"mcmc: sweeps must be an integer ≥ 1, got {sweeps!r}")
    if not (np.isfinite(T0) and np.isfinite(T_end) and T0 >= T_end > 0):
        raise ValueError(f"mcmc: need T0 ≥ T_end > 0, got T0={T0!r}, T_end={T_end!r}")
    rng = np.random.default_rng(seed)
    scores = LocalScores(problem, theta, pairwise)
    labels = scores.unary.argmax(axis=1)
    spread = np.concatenate([np.ptp(scores.of(labels, c), axis=1) for c in range(len(scores.colours))])
    scale = float(np.median(spread)) or 1.0
    best_labels = labels.copy()
    best = objective(problem, theta, labels, constrained=False, pairwise=pairwise)
    temperatures = scale * T0 * (T_end / T0) ** (np.arange(sweeps) / max(sweeps - 1, 1))
    for temperature in temperatures:
        for colour, nodes in enumerate(scores.colours):
            local = scores.of(labels, colour)
            # Gumbel-max trick: argmax(score/T + Gumbel) is a draw from softmax(score/T)
            labels[nodes] = np.argmax(local / temperature + rng.gumbel(size=local.shape), axis=1)
        value = objective(problem, theta, labels, constrained=False, pairwise=pairwise)
        if value > best:
            best, best_labels = value, labels.copy()
    return Solution(labels=best_labels, mu=np.eye(N_CLASSES)[best_labels], objective=best,
                    iterations=int(sweeps), converged=True)
