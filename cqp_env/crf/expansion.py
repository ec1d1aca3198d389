"""α-expansion (Boykov, Veksler & Zabih 2001) by graph cuts (PyMaxflow) on the energy −objective (Eq. 4.4a).

Each move lets every node keep its label or switch to α; the binary move energy is minimised exactly by
one min-cut when it is submodular. Pairwise terms here are rewards W_e ≥ 0 with W_e = same_e·A + diff_e·B,
and an edge's move term is submodular iff  W(a,b) + W(α,α) ≥ W(a,α) + W(α,b); contrast-sensitive edges
with diff_e > same_e (or a negative Θ) break this. Such terms are raised to a submodular upper bound
that is exact at the current labelling (the excess E00+E11−E01−E10 is added half to E01, half to E10):
a majorise–minimise step in the spirit of Rother et al. (2005)'s truncation, so the true energy of the
cut's labelling is ≤ the bound's minimum ≤ the current energy. A move is kept only if the true energy
strictly drops, so the energy never increases across moves.

Extra potentials (the robust Pⁿ cliques of `hop.py`) plug in through an object with `penalty(labels)`
and `add_move_terms(graph, labels, alpha)`.
"""
from __future__ import annotations

import maxflow
import numpy as np

from cqp_env.core.classes import N_CLASSES
from cqp_env.crf.model import label_matrices, labelling_solution, objective, pairwise_potentials, weighted_unary
from cqp_env.core.problem import Solution

ENERGY_TOLERANCE = 1e-9  # relative: a move must lower the energy by more than float noise to count


def energy(problem, theta, labels, pairwise: str = "constant", cliques=None) -> float:
    """−objective (unconstrained) plus the clique penalties: what α-expansion minimises."""
    value = -objective(problem, theta, labels, constrained=False, pairwise=pairwise)
    return value + (cliques.penalty(labels) if cliques is not None else 0.0)


def expansion_move(problem, theta, labels, alpha: int, pairwise: str = "constant", cliques=None) -> np.ndarray:
    """The labelling reached by the optimal (bounded, see module docstring) α-expansion move from `labels`."""
    m, (i, j) = problem.m, problem.edges.T
    unary = weighted_unary(problem, theta)
    same, diff = pairwise_potentials(problem, pairwise)
    _, a, b = label_matrices(theta)

    def pair_energy(p, q):
        return -(same * a[p, q] + diff * b[p, q])

    xi, xj = labels[i], labels[j]
    e00, e01, e10, e11 = pair_energy(xi, xj), pair_energy(xi, alpha), pair_energy(alpha, xj), pair_energy(alpha, alpha)
    excess = np.maximum(e00 + e11 - e01 - e10, 0.0)
    e01, e10 = e01 + excess / 2, e10 + excess / 2
    # E(t_i, t_j) = E00 + (E10−E00)·t_i + (E11−E10)·t_j + λ·(1−t_i)·t_j,  λ = E01+E10−E00−E11 ≥ 0
    cost0 = -unary[np.arange(m), labels]
    cost1 = (-unary[:, alpha] + np.bincount(i, e10 - e00, minlength=m) + np.bincount(j, e11 - e10, minlength=m))
    graph = maxflow.Graph[float](m, 2 * len(i))
    nodes = graph.add_nodes(m)
    # t = 1 (sink side) takes α: a source edge is cut when t = 1, a sink edge when t = 0
    graph.add_grid_tedges(nodes, np.maximum(cost1 - cost0, 0.0), np.maximum(cost0 - cost1, 0.0))
    if len(i):
        graph.add_edges(nodes[i], nodes[j], np.maximum(e01 + e10 - e00 - e11, 0.0), np.zeros(len(i)))
    if cliques is not None:
        cliques.add_move_terms(graph, labels, alpha)
    graph.maxflow()
    return np.where(graph.get_grid_segments(nodes), alpha, labels)


def alpha_expansion(problem, theta, pairwise: str = "constant", cliques=None, max_cycles: int = 20) -> Solution:
    """Cycle α over all labels from the unary argmax until no move lowers the energy (or `max_cycles`)."""
    if int(max_cycles) != max_cycles or max_cycles < 1:
        raise ValueError(f"alpha_expansion: max_cycles must be an integer ≥ 1, got {max_cycles!r}")
    labels = weighted_unary(problem, theta).argmax(axis=1)
    current = energy(problem, theta, labels, pairwise, cliques)
    converged, cycles = False, 0
    while cycles < max_cycles and not converged:
        cycles += 1
        improved = False
        for alpha in range(N_CLASSES):
            proposal = expansion_move(problem, theta, labels, alpha, pairwise, cliques)
            value = energy(problem, theta, proposal, pairwise, cliques)
            if value < current - ENERGY_TOLERANCE * (1.0 + abs(current)):
                labels, current, improved = proposal, value, True
        converged = not improved
    return labelling_solution(problem, theta, labels, pairwise, cycles, converged)
