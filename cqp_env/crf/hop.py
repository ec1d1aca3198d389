"""Higher-order potentials (Eq. 2.15): robust Pⁿ Potts soft constraints on the laser segments (Kohli, Ladický
& Torr 2009), minimised with α-expansion (`expansion.py`).

For a laser segment c with |c| superpixels, ψ_c(y_c) = min(γ_c, (γ_c / Q_c)·min_l N_l(y_c)), where N_l counts
the members not labelled l: a segment pays in proportion to its inconsistent members, truncated at γ_c
once Q_c of them disagree. Here Q_c = truncation·|c| (truncation < 1/2, so that at most one label is
dominant) and γ_c = gamma_max·|c| (each member's share of a fully split segment costs gamma_max).
"""
from __future__ import annotations

import numpy as np

from cqp_env.core.classes import N_CLASSES
from cqp_env.crf.expansion import alpha_expansion


class RobustPn:
    """Robust Pⁿ Potts potentials on cliques of nodes; the expansion move takes two auxiliary nodes per clique."""

    def __init__(self, group: np.ndarray, truncation: float = 0.1, gamma_max: float = 1.0):
        if not 0 < truncation < 0.5:
            raise ValueError(f"hop: truncation (Q as a fraction of the segment) must lie in (0, 0.5), got {truncation!r}")
        if not (np.isfinite(gamma_max) and gamma_max >= 0):
            raise ValueError(f"hop: gamma_max must be a finite number ≥ 0, got {gamma_max!r}")
        group = np.asarray(group)
        sizes = np.bincount(group[group >= 0])
        keep = (group >= 0) & (sizes[np.maximum(group, 0)] >= 2) if len(sizes) else np.zeros(len(group), bool)
        self.members = np.flatnonzero(keep)
        _, self.clique = np.unique(group[self.members], return_inverse=True)
        self.size = np.bincount(self.clique).astype(np.float64)
        self.gamma = gamma_max * self.size
        self.slope = self.gamma / (truncation * self.size)  # γ_c / Q_c
        self.n_cliques = len(self.size)

    def _counts(self, labels):
        """counts[c, l]: members of clique c labelled l."""
        flat = self.clique * N_CLASSES + labels[self.members]
        return np.bincount(flat, minlength=self.n_cliques * N_CLASSES).reshape(self.n_cliques, N_CLASSES)

    def penalty(self, labels) -> float:
        """Σ_c ψ_c(y_c) of a labelling."""
        if not self.n_cliques:
            return 0.0
        inconsistent = self.size - self._counts(labels).max(axis=1)
        return float(np.minimum(self.gamma, self.slope * inconsistent).sum())

    def add_move_terms(self, graph, labels, alpha: int):
        """Add the α-expansion move of ψ_c to a PyMaxflow graph whose first m nodes are the move variables t.

        With t_i = 1 meaning "switch to α", d the most frequent label ≠ α and r0 = slope·N_d(current),
        ψ_c(t) = f1 + f2 − γ_c (exact since at most one of N_α, N_d can be below Q_c) with
          f1 = min_{z1} γ·(1−z1) + slope·z1·Σ_{i: y_i≠α} (1−t_i)    (switching members to α lowers it)
          f2 = min_{z2} γ·z2 + (1−z2)·(r0 + slope·Σ_{i: y_i=d} t_i)  (members leaving d raise it)
        and both products are submodular pairs, one graph edge each.
        """
        if not self.n_cliques:
            return
        counts = self._counts(labels)
        counts[:, alpha] = -1
        dominant = counts.argmax(axis=1)
        r0 = self.slope * (self.size - counts[np.arange(self.n_cliques), dominant])
        z1 = graph.add_nodes(self.n_cliques)
        z2 = graph.add_nodes(self.n_cliques)
        zeros = np.zeros(self.n_cliques)
        graph.add_grid_tedges(z1, zeros, self.gamma)  # z1 = 0 costs γ
        graph.add_grid_tedges(z2, self.gamma, r0)     # z2 = 1 costs γ, z2 = 0 costs r0
        member_labels = labels[self.members]
        slope = self.slope[self.clique]
        leaving = member_labels != alpha               # [t_i = 0, z1 = 1] costs slope
        graph.add_edges(self.members[leaving], z1[self.clique[leaving]], slope[leaving], np.zeros(leaving.sum()))
        dominant_member = member_labels == dominant[self.clique]  # [z2 = 0, t_i = 1] costs slope
        graph.add_edges(z2[self.clique[dominant_member]], self.members[dominant_member], slope[dominant_member],
                        np.zeros(dominant_member.sum()))


def hop(problem, theta, pairwise: str = "constant", truncation: float = 0.1, gamma_max: float = 1.0,
        max_cycles: int = 20):
    """α-expansion on the CRF plus robust Pⁿ potentials on the laser segments (soft laser constraints)."""
    return alpha_expansion(problem, theta, pairwise, RobustPn(problem.group, truncation, gamma_max), max_cycles)
