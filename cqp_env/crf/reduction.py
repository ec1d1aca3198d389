"""Null-space reduction of the laser-constrained CRF (Eq. 3.13–3.17, Figure 3.3): one reduced node per laser group.

Z is the 0/1 matrix mapping every superpixel to its reduced node (its laser group, or itself when
unconstrained), so ZᵀQZ merges groups. Because every edge's table is W_e = same_e·A(Θ) + diff_e·B(Θ),
the reduced pairwise structure is two symmetric sparse w×w matrices S and D of summed same_e / diff_e,
independent of Θ. The reduced relaxed objective is

    J(μ) = Σ_r ρ_r·μ_r + ½ Σ_{r,s} μ_rᵀ (S_rs A + D_rs B) μ_s,   ρ_r = θ^unary ⊙ Σ_{i∈r} ψ_i,

with edges inside a group on the diagonal of S and D counted twice, so that ∂J/∂μ = ρ + SμA + DμB
(Eq. 3.18). A reduction depends on the problem and the pairwise form only; it is built once and cached.
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from cqp_env.crf.model import label_matrices, pairwise_potentials

_CACHE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
_INPUTS = ("unary", "edges", "dissim", "group", "agree", "differ")  # a reduction and the loss targets cached on it


@dataclass(frozen=True, eq=False)
class Reduction:
    """The reduced CRF of one problem: node map (Z), summed unaries and the sparse coupling of S and D."""

    node: np.ndarray          # (m,) reduced node of each superpixel: Z as an index map
    members: sp.csr_matrix    # (w, m) Zᵀ, sums superpixel quantities into reduced nodes
    unary: np.ndarray         # (w, 7) Zᵀψ, summed unaries (not yet weighted by Θ)
    coupling: sp.csr_matrix   # S (w, w) when D = ratio·S, else (2w, w) with rows 2r, 2r+1 = S_r, D_r
    ratio: float | None       # D = ratio·S (the constant pairwise of Eq. 4.2), None when not proportional
    same_rows: np.ndarray     # (w,) row sums of S
    diff_rows: np.ndarray     # (w,) row sums of D
    constrained: bool

    @property
    def w(self) -> int:
        """Number of reduced nodes."""
        return len(self.unary)

    def couple(self, x):
        """One sparse product: Sx, or [Sx | Dx] side by side; times pair_matrix(Θ) it is SxA + DxB."""
        product = self.coupling @ x
        return product if self.ratio is not None else product.reshape(self.w, 2 * x.shape[1])

    def pair_matrix(self, theta):
        """A + ratio·B (7×7), or the 14×7 stack [A; B], matching couple()."""
        return self.pair_from(*label_matrices(theta)[1:])

    def pair_from(self, a, b):
        """pair_matrix from the label matrices A and B themselves."""
        return a + self.ratio * b if self.ratio is not None else np.vstack([a, b])

    def pair_gradient(self, grad):
        """Split a gradient with respect to pair_matrix(Θ) into those with respect to A and B."""
        if self.ratio is not None:
            return grad, self.ratio * grad
        return grad[: len(grad) // 2], grad[len(grad) // 2:]

    def dense_pairwise(self, theta):
        """Dense (w, w, 7, 7) tables S_rs A + D_rs B, for enumeration on tiny problems only."""
        _, a, b = label_matrices(theta)
        s, d = self.dense_blocks()
        return s[:, :, None, None] * a + d[:, :, None, None] * b

    def dense_blocks(self):
        """S and D as dense w×w arrays (tiny problems and tests only)."""
        if self.ratio is not None:
            s = self.coupling.toarray()
            return s, self.ratio * s
        both = self.coupling.toarray().reshape(self.w, 2, self.w)
        return both[:, 0], both[:, 1]

    def expand(self, mu_reduced):
        """Zμ: the per-superpixel soft assignment (m×7) of a reduced one (w×7)."""
        return mu_reduced[self.node]


def reduce_problem(problem, pairwise: str = "constant", constrained: bool = True) -> Reduction:
    """The (cached) reduction of `problem`; constrained=False gives every superpixel its own node (QP).

    The cache is dropped when one of the problem's input arrays (_INPUTS) is replaced;
    arrays changed in place are not detected (treat a solved FrameProblem as immutable)."""
    inputs = tuple(getattr(problem, name) for name in _INPUTS)
    per_problem = _CACHE.get(problem)
    if per_problem is None or any(a is not b for a, b in zip(per_problem["inputs"], inputs)):
        per_problem = _CACHE[problem] = {"inputs": inputs}
    key = (pairwise, bool(constrained))
    if key not in per_problem:
        per_problem[key] = _build(problem, pairwise, bool(constrained))
    return per_problem[key]


def reduced_objective(reduction: Reduction, theta, mu_reduced) -> float:
    """The reduced relaxed objective J(μ) of Eq. 3.17a."""
    unary_w = label_matrices(theta)[0]
    pair = (mu_reduced * (reduction.couple(mu_reduced) @ reduction.pair_matrix(theta))).sum()
    return float((reduction.unary * unary_w * mu_reduced).sum() + 0.5 * pair)


def _build(problem, pairwise: str, constrained: bool) -> Reduction:
    m = problem.m
    if constrained:
        group = problem.group
        free = group < 0
        node = group.copy()
        node[free] = problem.n_groups + np.arange(int(free.sum()))
    else:
        node = np.arange(m)
    w = int(node.max()) + 1
    members = sp.csr_matrix((np.ones(m), (node, np.arange(m))), shape=(w, m))
    same, diff = pairwise_potentials(problem, pairwise)
    r, s = node[problem.edges[:, 0]], node[problem.edges[:, 1]]
    ratio = _ratio(same, diff)
    if ratio is not None:
        rows, cols, data, n_rows = np.concatenate([r, s]), np.concatenate([s, r]), np.concatenate([same, same]), w
    else:
        rows, cols = np.concatenate([2 * r, 2 * s, 2 * r + 1, 2 * s + 1]), np.concatenate([s, r, s, r])
        data, n_rows = np.concatenate([same, same, diff, diff]), 2 * w
    coupling = sp.csr_matrix((data, (rows, cols)), shape=(n_rows, w))
    coupling.sum_duplicates()
    # each edge adds its potential to both end nodes' rows (twice to one node's row inside a group)
    same_rows = np.bincount(np.concatenate([r, s]), np.concatenate([same, same]), minlength=w)
    diff_rows = np.bincount(np.concatenate([r, s]), np.concatenate([diff, diff]), minlength=w)
    return Reduction(node=node, members=members, unary=members @ problem.unary, coupling=coupling, ratio=ratio,
                     same_rows=same_rows, diff_rows=diff_rows, constrained=constrained)


def _ratio(same, diff):
    """κ when diff_e = κ·same_e on every edge (the constant pairwise of Eq. 4.2), else None."""
    if len(same) == 0:
        return 0.0
    if np.any(same <= 0):
        return None
    kappa = float(diff[0] / same[0])
    return kappa if np.allclose(diff, kappa * same, rtol=1e-12, atol=0.0) else None
