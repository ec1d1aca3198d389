"""The reduced relaxed CQP (Eq. 3.17) handed to a general-purpose constrained optimiser (SciPy SLSQP or
trust-constr): the "solve the quadratic program directly" line of Figure 3.12 that CQP is compared with.

Variables are the reduced μ (w×7) with Σ_p μ_rp = 1 and 0 ≤ μ ≤ 1; the optimiser minimises −J(μ) with
the closed-form gradient ρ + [Sμ | Dμ]·[A; B] (Eq. 3.18), from the normalised reduced unaries. Labels
are the argmax of μ, so groups are kept, and the objective is Eq. 4.4a's (constrained).
"""
from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp
from scipy.optimize import Bounds, LinearConstraint, minimize

from cqp_env.core.classes import N_CLASSES
from cqp_env.crf.model import label_matrices, objective
from cqp_env.crf.reduction import reduce_problem, reduced_objective
from cqp_env.core.problem import Solution

OPTIMISERS = ("SLSQP", "trust-constr")


class TimeLimitReached(Exception):
    """Raised from the optimiser's callback once the time limit has passed."""


def reduced_value_and_gradient(reduction, theta, mu):
    """J(μ) of Eq. 3.17a and ∂J/∂μ (w×7) of Eq. 3.18 for the reduced soft assignment μ."""
    rho = reduction.unary * label_matrices(theta)[0]
    gradient = rho + reduction.couple(mu) @ reduction.pair_matrix(theta)
    return reduced_objective(reduction, theta, mu), gradient


def solve_general(problem, theta, pairwise: str = "constant", optimiser: str = "SLSQP",
                  time_limit: float = 60.0, max_iter: int = 1000) -> Solution:
    """Maximise the reduced relaxation with `optimiser`; stops (converged=False) after `time_limit` seconds."""
    if optimiser not in OPTIMISERS:
        raise ValueError(f"optimiser must be one of {OPTIMISERS}, got {optimiser!r}")
    if not time_limit > 0:
        raise ValueError(f"time_limit must be > 0 seconds, got {time_limit!r}")
    reduction = reduce_problem(problem, pairwise, constrained=True)
    w = reduction.w
    rho = np.maximum(reduction.unary * label_matrices(theta)[0], 0.0) + 1e-12
    start = (rho / rho.sum(axis=1, keepdims=True)).ravel()

    def negative(x):
        value, gradient = reduced_value_and_gradient(reduction, theta, x.reshape(w, N_CLASSES))
        return -value, -gradient.ravel()

    rows = sp.kron(sp.identity(w), np.ones((1, N_CLASSES)), format="csr")
    simplex = LinearConstraint(rows if optimiser == "trust-constr" else rows.toarray(), 1.0, 1.0)
    deadline = time.perf_counter() + time_limit
    last = {"x": start}

    def callback(x, *_):
        last["x"] = np.asarray(getattr(x, "x", x))
        if time.perf_counter() > deadline:
            raise TimeLimitReached

    try:
        result = minimize(negative, start, jac=True, method=optimiser, bounds=Bounds(0.0, 1.0),
                          constraints=[simplex], callback=callback, options={"maxiter": int(max_iter)})
        x, iterations, converged = result.x, int(result.get("nit", 0)), bool(result.success)
    except TimeLimitReached:
        x, iterations, converged = last["x"], -1, False
    mu_reduced = np.clip(x.reshape(w, N_CLASSES), 0.0, 1.0)
    labels = mu_reduced.argmax(axis=1)[reduction.node]
    return Solution(labels=labels, mu=reduction.expand(mu_reduced / mu_reduced.sum(axis=1, keepdims=True)),
                    objective=objective(problem, theta, labels, constrained=True, pairwise=pairwise),
                    iterations=max(iterations, 0), converged=converged)
