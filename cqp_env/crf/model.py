"""The Θ-weighted CRF of Eq. 4.4a: unary weights, pairwise label matrices, and the discrete objective.

Every edge's pairwise table factors as  W_e = same_e · A(Θ) + diff_e · B(Θ),  where same_e / diff_e
are the pairwise potentials of Eq. 3.5 (contrast-sensitive) or Eq. 4.2 (constant) for equal and
different labels, A = diag(2·on_diag) and B[p, q] = off_diag[p] + off_diag[q] (p ≠ q, zero diagonal).
The factor 2 and the sum come from Eq. 4.4a's double sum over ordered neighbour pairs
(i, j ∈ N(i)): the pair contributes θ_pq ψ + θ_qp ψ, and θ_pq (Eq. 4.3a) depends on p only.
So the objective over undirected edges with W_e equals the thesis's double sum.
"""
from __future__ import annotations

import numpy as np

from cqp_env.core.classes import N_CLASSES, theta_parts
from cqp_env.core.problem import Solution

PAIRWISE_FORMS = ("contrast", "constant")
CONSTANT_SAME, CONSTANT_DIFF = 1.0, 0.01  # Eq. 4.2


def pairwise_potentials(problem, pairwise: str = "constant"):
    """Per-edge potentials (same_e, diff_e) for equal and different labels (Eq. 3.5 or Eq. 4.2)."""
    if pairwise == "contrast":
        d2 = problem.dissim ** 2
        return 1.0 - d2, d2
    if pairwise == "constant":
        n_edges = len(problem.edges)
        return np.full(n_edges, CONSTANT_SAME), np.full(n_edges, CONSTANT_DIFF)
    raise ValueError(f"pairwise must be one of {PAIRWISE_FORMS}, got {pairwise!r}")


def label_matrices(theta):
    """Θ → (unary weights (7,), A (7×7), B (7×7)) with W_e = same_e·A + diff_e·B (symmetric)."""
    unary_w, on_diag, off_diag = theta_parts(np.asarray(theta, dtype=np.float64))
    a = np.diag(2.0 * on_diag)
    b = off_diag[:, None] + off_diag[None, :]
    np.fill_diagonal(b, 0.0)
    return unary_w, a, b


def weighted_unary(problem, theta):
    """θ_p^unary ψ_i(y_i^p), the m×7 linear coefficients of Eq. 4.4a."""
    return problem.unary * label_matrices(theta)[0][None, :]


def groups_split(problem, labels) -> bool:
    """True when some laser group's superpixels carry more than one label."""
    constrained = problem.group >= 0
    if not constrained.any():
        return False
    g, lab = problem.group[constrained], np.asarray(labels)[constrained]
    low = np.full(problem.n_groups, N_CLASSES)
    high = np.full(problem.n_groups, -1)
    np.minimum.at(low, g, lab)
    np.maximum.at(high, g, lab)
    return bool(np.any(low != high))


def objective(problem, theta, labels, constrained: bool = True, pairwise: str = "constant") -> float:
    """The discrete objective of Eq. 4.4a (to be maximised) of a labelling; −inf if constrained and a group is split."""
    labels = np.asarray(labels)
    if labels.shape != (problem.m,):
        raise ValueError(f"labels must have shape ({problem.m},), got {labels.shape}")
    if labels.min() < 0 or labels.max() >= N_CLASSES:
        raise ValueError(f"labels must lie in 0..{N_CLASSES - 1}, got {labels.min()}..{labels.max()}")
    if constrained and groups_split(problem, labels):
        return -np.inf
    unary = weighted_unary(problem, theta)[np.arange(problem.m), labels].sum()
    same, diff = pairwise_potentials(problem, pairwise)
    _, a, b = label_matrices(theta)
    li, lj = labels[problem.edges[:, 0]], labels[problem.edges[:, 1]]
    pair = (same * a[li, lj] + diff * b[li, lj]).sum()
    return float(unary + pair)


def labelling_solution(problem, theta, labels, pairwise, iterations, converged=True) -> Solution:
    """A discrete method's answer: one-hot μ and the (unconstrained) objective of its labelling."""
    return Solution(labels=labels, mu=np.eye(N_CLASSES)[labels], iterations=iterations, converged=converged,
                    objective=objective(problem, theta, labels, constrained=False, pairwise=pairwise))


def relaxed_objective(problem, theta, mu, pairwise: str = "constant") -> float:
    """The relaxed objective (Eq. 3.9a / 4.4a) of soft assignments μ (m×7, rows on the simplex)."""
    same, diff = pairwise_potentials(problem, pairwise)
    _, a, b = label_matrices(theta)
    mi, mj = mu[problem.edges[:, 0]], mu[problem.edges[:, 1]]
    pair = (same * np.einsum("ep,pq,eq->e", mi, a, mj) + diff * np.einsum("ep,pq,eq->e", mi, b, mj)).sum()
    return float((weighted_unary(problem, theta) * mu).sum() + pair)
