"""The unary baseline of Table 3.2: argmax of the plain (fused pLDA/FCN) unary potentials ψ, no pairwise terms, no constraints."""
from __future__ import annotations

import numpy as np

from cqp_env.core.classes import N_CLASSES
from cqp_env.crf.model import objective
from cqp_env.core.problem import Solution


def solve_unary(problem, theta, pairwise: str = "constant") -> Solution:
    """Label every superpixel with argmax_p ψ_i(y_i^p); μ is ψ normalised per superpixel."""
    total = problem.unary.sum(axis=1, keepdims=True)
    mu = np.where(total > 0, problem.unary / np.where(total > 0, total, 1.0), 1.0 / N_CLASSES)
    labels = problem.unary.argmax(axis=1)
    value = objective(problem, theta, labels, constrained=False, pairwise=pairwise)
    return Solution(labels=labels, mu=mu, objective=value, iterations=0)
