"""`solve(problem, theta, method=...)`: one entry point for the CQP solver and every baseline of Table 3.2."""
from __future__ import annotations

import importlib

import numpy as np

from cqp_env.problem import Solution

# method name -> "module:function" inside cqp_env.crf; each function takes
# (problem, theta, pairwise=..., **options) and returns a Solution.
METHODS = {
    "cqp": "cqp:solve_cqp",
    "qp": "cqp:solve_qp",
    "unary": "unary:solve_unary",
    "exact": "exact:solve_exact",
    "icm": "icm:icm",
    "mcmc": "mcmc:mcmc",
    "lbp": "lbp:lbp",
    "hop": "hop:hop",
}


def solve(problem, theta, method: str = "cqp", pairwise: str = "constant", **options) -> Solution:
    """Solve the CRF of `problem` under Θ with `method` (see METHODS); options go to the method."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {sorted(METHODS)}, got {method!r}")
    theta = np.asarray(theta, dtype=np.float64)
    if theta.shape != (21,) or not np.all(np.isfinite(theta)):
        raise ValueError(f"theta must be 21 finite numbers, got shape {theta.shape}")
    module_name, function_name = METHODS[method].split(":")
    function = getattr(importlib.import_module(f"cqp_env.crf.{module_name}"), function_name)
    return function(problem, theta, pairwise=pairwise, **options)
