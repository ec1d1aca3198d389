"""Iterated conditional modes (Besag 1986): each node in turn takes its best label given its neighbours' labels.

Starts from the unary argmax and updates one independent set (colour class) at a time, which is exactly
sequential ICM in colour order, vectorised. A node changes label only on a strict gain, so the objective
never decreases and the sweeps stop at a local optimum. Laser groups are not used (Table 3.2, image only).
"""
from __future__ import annotations

import numpy as np

from cqp_env.crf.conditional import LocalScores
from cqp_env.crf.model import labelling_solution
from cqp_env.core.problem import Solution

GAIN_TOLERANCE = 1e-12  # relative: a change must beat the current score by more than float noise


def icm(problem, theta, pairwise: str = "constant", max_iter: int = 100) -> Solution:
    """ICM from the unary argmax for at most `max_iter` sweeps; converged when a sweep changes nothing."""
    if int(max_iter) != max_iter or max_iter < 0:
        raise ValueError(f"icm: max_iter must be an integer ≥ 0, got {max_iter!r}")
    scores = LocalScores(problem, theta, pairwise)
    labels = scores.unary.argmax(axis=1)
    converged, sweeps = False, 0
    while sweeps < max_iter and not converged:
        sweeps += 1
        changed = 0
        for colour, nodes in enumerate(scores.colours):
            local = scores.of(labels, colour)
            best = local.argmax(axis=1)
            rows = np.arange(len(nodes))
            current = local[rows, labels[nodes]]
            gain = local[rows, best] > current + GAIN_TOLERANCE * (1.0 + np.abs(current))
            labels[nodes[gain]] = best[gain]
            changed += int(gain.sum())
        converged = changed == 0
    return labelling_solution(problem, theta, labels, pairwise, sweeps, converged)
