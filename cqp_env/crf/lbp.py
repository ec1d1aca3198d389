"""Max-product loopy belief propagation (Pearl 1988; thesis §2.2.1, Eq. 2.18–2.20) in log space, damped.

Messages over all directed edges are updated in parallel: msg[e, 0] is i→j (a function of y_j) and
msg[e, 1] is j→i, each  m_{i→j}(y_j) = max_{y_i} [U_i(y_i) + W_e(y_i, y_j) + Σ_{k∈N(i)\\j} m_{k→i}(y_i)],
normalised to max 0 and mixed with the previous message by `damping`. Since W_e = same_e·A + diff_e·B with
A diagonal and B[p, q] = off_p + off_q (p ≠ q), the max over y_i takes O(7), not O(49): it is the larger of
the equal-label term and the best other label (top two of cavity + diff_e·off). Exact on trees. Labels are
the belief argmax; on loopy graphs the best decoding over the iterations is kept. Laser groups are unused.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from cqp_env.core.classes import theta_parts
from cqp_env.crf.model import label_matrices, objective, pairwise_potentials, weighted_unary
from cqp_env.core.problem import Solution


def lbp(problem, theta, pairwise: str = "constant", damping: float = 0.5, max_iter: int = 100,
        tol: float = 1e-6) -> Solution:
    """Max-product LBP until the largest message change is below `tol` or `max_iter` iterations."""
    if not 0 <= damping < 1:
        raise ValueError(f"lbp: damping must lie in [0, 1), got {damping!r}")
    if int(max_iter) != max_iter or max_iter < 1:
        raise ValueError(f"lbp: max_iter must be an integer ≥ 1, got {max_iter!r}")
    if not tol > 0:
        raise ValueError(f"lbp: tol must be > 0, got {tol!r}")
    m, edges = problem.m, problem.edges
    n_edges = len(edges)
    unary = weighted_unary(problem, theta)
    same, diff = pairwise_potentials(problem, pairwise)
    equal = same[:, None, None] * np.diag(label_matrices(theta)[1])[None, None, :]  # W_e(p, p), E×1×7
    other = diff[:, None, None] * theta_parts(theta)[2][None, None, :]              # diff_e·off_p, E×1×7
    # incoming[k, d]: directed message d (column-major over msg E×2) arrives at node k
    receivers = np.concatenate([edges[:, 1], edges[:, 0]])
    incoming = sp.csr_matrix((np.ones(2 * n_edges), (receivers, np.arange(2 * n_edges))), shape=(m, 2 * n_edges))
    senders = np.stack([edges[:, 0], edges[:, 1]], axis=1)  # msg[e, s] is sent by senders[e, s]
    msg = np.zeros((n_edges, 2, unary.shape[1]))

    def beliefs(messages):
        return unary + incoming @ np.concatenate([messages[:, 0], messages[:, 1]])

    best_labels = unary.argmax(axis=1)
    best = objective(problem, theta, best_labels, constrained=False, pairwise=pairwise)
    converged, iteration = False, 0
    while iteration < max_iter and not converged:
        iteration += 1
        belief = beliefs(msg)
        # cavity: the sender's belief without the message that came back along the same edge
        cavity = belief[senders] - msg[:, ::-1]
        new = np.maximum(cavity + equal, _best_other(cavity + other) + other)
        new -= new.max(axis=2, keepdims=True)
        new = (1.0 - damping) * new + damping * msg
        converged = bool(np.abs(new - msg).max() < tol) if n_edges else True
        msg = new
        labels = beliefs(msg).argmax(axis=1)
        value = objective(problem, theta, labels, constrained=False, pairwise=pairwise)
        if value > best:
            best, best_labels = value, labels
    belief = beliefs(msg)
    mu = np.exp(belief - belief.max(axis=1, keepdims=True))
    return Solution(labels=best_labels, mu=mu / mu.sum(axis=1, keepdims=True), objective=best,
                    iterations=iteration, converged=converged)


def _best_other(values):
    """max_{p ≠ q} values[..., p] for every q, from the top two entries of the last axis."""
    top = values.argmax(axis=-1)[..., None]
    first = np.take_along_axis(values, top, axis=-1)
    second = np.where(np.arange(values.shape[-1]) == top, -np.inf, values).max(axis=-1, keepdims=True)
    return np.where(np.arange(values.shape[-1]) == top, second, first)
