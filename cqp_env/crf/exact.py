"""Exact MAP by enumeration over the reduced nodes: the reference that CQP and the baselines are held to.

All 7^w labellings of the reduced nodes are scored. The last k ≤ 5 nodes are scored as a broadcast
7×…×7 tensor per labelling of the others, so chunks of whole labellings are evaluated without Python
loops over labellings. Refuses problems with more than MAX_NODES reduced nodes.
"""
from __future__ import annotations

import numpy as np

from cqp_env.core.classes import N_CLASSES
from cqp_env.crf.model import label_matrices, objective
from cqp_env.crf.reduction import reduce_problem
from cqp_env.core.problem import Solution

MAX_NODES = 10
_INNER = 5           # nodes scored as one broadcast tensor
_CHUNK = 1 << 21     # scores held in memory at once


def solve_exact(problem, theta, pairwise: str = "constant", constrained: bool = True) -> Solution:
    """The labelling maximising Eq. 4.4a, groups tied (constrained) or free; `iterations` = labellings scored."""
    reduction = reduce_problem(problem, pairwise, constrained)
    if reduction.w > MAX_NODES:
        raise ValueError(
            f"exact enumeration handles at most {MAX_NODES} reduced nodes, this problem has {reduction.w} "
            f"(m={problem.m}, constrained={constrained}); use a smaller problem")
    unary_w, _, _ = label_matrices(theta)
    tables = reduction.dense_pairwise(theta)
    w = reduction.w
    # objective = Σ_r lin_r[l_r] + Σ_{r<s} tables[r, s, l_r, l_s]; self terms enter with ½ (Eq. 3.17a)
    lin = reduction.unary * unary_w + 0.5 * np.einsum("rrpp->rp", tables)
    labels_reduced = _enumerate(lin, tables, w)
    labels = labels_reduced[reduction.node]
    mu = np.eye(N_CLASSES)[labels]
    value = objective(problem, theta, labels, constrained=constrained, pairwise=pairwise)
    return Solution(labels=labels, mu=mu, objective=value, iterations=N_CLASSES ** w)


def _enumerate(lin, tables, w):
    """argmax over all labellings; the first n_outer nodes are listed, the rest broadcast."""
    n = N_CLASSES
    k = min(w, _INNER)
    n_outer = w - k
    inner = _score_tensor(lin[n_outer:], tables[n_outer:, n_outer:])          # (n,)*k
    outer = np.indices((n,) * n_outer, dtype=np.int64).reshape(n_outer, n ** n_outer).T  # (n**n_outer, n_outer)
    outer_score = _score_list(lin[:n_outer], tables[:n_outer, :n_outer], outer)
    # conditional unaries of the inner nodes given each outer labelling: Σ_r tables[r, s, l_r, :]
    cross = tables[:n_outer, n_outer:]                                         # (n_outer, k, n, n)
    conditional = cross[np.arange(n_outer)[None, :], :, outer, :].sum(axis=1)  # (n**n_outer, k, n)
    chunk = max(1, _CHUNK // inner.size)
    best_value, best_index = -np.inf, 0
    for start in range(0, len(outer), chunk):
        rows = slice(start, start + chunk)
        scores = inner[None] + outer_score[rows].reshape((-1,) + (1,) * k)
        for s in range(k):
            shape = [-1] + [1] * k
            shape[1 + s] = n
            scores = scores + conditional[rows, s].reshape(shape)
        flat = scores.reshape(-1)
        index = int(flat.argmax())
        if flat[index] > best_value:
            best_value, best_index = flat[index], start * inner.size + index
    outer_index, inner_index = divmod(best_index, inner.size)
    return np.concatenate([outer[outer_index], np.unravel_index(inner_index, inner.shape)]).astype(np.int64)


def _score_tensor(lin, tables):
    """Scores of all labellings of a few nodes as a broadcast (n,)*k tensor."""
    k = len(lin)
    score = np.zeros((N_CLASSES,) * k)
    for r in range(k):
        score = score + _along(lin[r], (r,), k)
        for s in range(r + 1, k):
            score = score + _along(tables[r, s], (r, s), k)
    return score


def _score_list(lin, tables, labellings):
    """Scores of an explicit list of labellings (rows) of a few nodes."""
    score = np.zeros(len(labellings))
    k = len(lin)
    for r in range(k):
        score += lin[r, labellings[:, r]]
        for s in range(r + 1, k):
            score += tables[r, s, labellings[:, r], labellings[:, s]]
    return score


def _along(values, axes, k):
    """Reshape a table over the given axes so it broadcasts into a k-dimensional labelling tensor."""
    shape = [1] * k
    for axis in axes:
        shape[axis] = N_CLASSES
    return values.reshape(shape)
