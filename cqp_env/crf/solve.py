"""`solve(problem, theta, method=...)`: one entry point for the CQP solver and every baseline of Table 3.2."""
from __future__ import annotations

import numpy as np

from cqp_env.crf.cqp import solve_cqp, solve_qp
from cqp_env.crf.exact import solve_exact
from cqp_env.crf.hop import hop
from cqp_env.crf.icm import icm
from cqp_env.crf.lbp import lbp
from cqp_env.crf.mcmc import mcmc
from cqp_env.crf.unary import solve_unary
from cqp_env.core.problem import Solution

# method name -> function taking (problem, theta, pairwise=..., **options) and returning a Solution
METHODS = {
    "cqp": solve_cqp,
    "qp": solve_qp,
    "unary": solve_unary,
    "exact": solve_exact,
    "icm": icm,
    "mcmc": mcmc,
    "lbp": lbp,
    "hop": hop,
}


def solve(problem, theta, method: str = "cqp", pairwise: str = "constant", **options) -> Solution:
    """Solve the CRF of `problem` under Θ with `method` (see METHODS); options go to the method."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {sorted(METHODS)}, got {method!r}")
    theta = np.asarray(theta, dtype=np.float64)
    if theta.shape != (21,) or not np.all(np.isfinite(theta)):
        raise ValueError(f"theta must be 21 finite numbers, got shape {theta.shape}")
    return METHODS[method](problem, theta, pairwise=pairwise, **options)
