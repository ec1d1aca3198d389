"""The CQP solver (Algorithm 5): multiplicative fixed-point updates (Eq. 3.18/3.19) on the reduced problem.

μ_r ← μ_r ⊙ q_r / (μ_r·q_r),  q = ρ + SμA + DμB (+ a per-node constant),  started from the normalised
reduced unaries. Every iteration is one sparse product over all reduced nodes at once. The update needs
q ≥ 0; when Θ has negative entries, each node's q is raised by a constant c_r taken from a lower bound of q
over the simplex. Adding a constant to all labels of a node leaves the fixed points unchanged, and with
Θ ≥ 0 (and the potentials ≥ 0) c = 0, so the update is exactly the thesis's and never decreases J
(Baum–Eagon). The same code with every superpixel its own node is the unconstrained QP of Zhang et al.
Iteration stops when J(μ) improves by less than tol·max(1, |J|): tol = 1e-4 takes ~25 iterations at
m = 1600 (the thesis's figure); tol = 1e-6 takes 4× as many for < 0.5 % more J on random problems.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cqp_env.core.classes import N_CLASSES, N_THETA
from cqp_env.crf import fixed_point_kernel
from cqp_env.crf.model import label_matrices, objective
from cqp_env.crf.reduction import Reduction, reduce_problem
from cqp_env.core.problem import Solution


_ONES = np.ones(N_CLASSES)


@dataclass(frozen=True)
class Coefficients:
    """Θ applied to a reduction: weighted unaries ρ, the [A; B] stack, and the per-node shifts of q and of ρ.

    Built once per (problem, Θ); the solver, the loss and its reverse pass all read Θ through it."""

    rho: np.ndarray         # (w, 7) θ^unary ⊙ Zᵀψ
    pair: np.ndarray        # Reduction.pair_from(A, B), so that q = ρ + c + couple(μ) @ pair
    shift: np.ndarray       # (w,) c_r ≥ 0 making q ≥ 0 on the whole simplex
    init_shift: np.ndarray  # (w,) raises ρ_r to ≥ 0 for the initial point
    rho_shifted: np.ndarray  # (w, 7) ρ + c
    shift_total: float       # Σ_r c_r
    a: np.ndarray            # (7, 7) A(Θ) = diag(2·on_diag)
    b: np.ndarray            # (7, 7) B(Θ), off_diag[p] + off_diag[q] off the diagonal
    lower: np.ndarray | None  # (w, 7) the lower bound of q that c is taken from; None when c = 0 (Θ ≥ 0)


@dataclass(frozen=True)
class Step:
    """One fixed-point update: the next μ, the gradient q at the current μ, the normaliser μ·q and couple(μ)."""

    mu_next: np.ndarray
    q: np.ndarray
    norm: np.ndarray
    coupled: np.ndarray


@dataclass
class RelaxedSolution:
    """The relaxed CQP optimum: μ per superpixel and per reduced node, labels, J(μ), iteration count."""

    mu: np.ndarray
    labels: np.ndarray
    reduced_mu: np.ndarray
    relaxed_objective: float
    iterations: int
    converged: bool


def coefficients(reduction: Reduction, theta) -> Coefficients:
    """Weighted reduced unaries, the pair matrix and the per-node shifts c_r = max(0, −min_p lower bound of q_rp)."""
    unary_w, a, b = label_matrices(theta)
    rho = reduction.unary * unary_w
    pair = reduction.pair_from(a, b)
    if a.min() >= 0 and b.min() >= 0 and rho.min() >= 0:
        # the thesis's case (Θ ≥ 0): the row minima of A and B are 0, the lower bound is ρ ≥ 0, no shift
        no_shift = np.zeros(len(rho))
        return Coefficients(rho=rho, pair=pair, shift=no_shift, init_shift=no_shift, rho_shifted=rho,
                            shift_total=0.0, a=a, b=b, lower=None)
    # Σ_q μ_sq W[p, q] ≥ min_q W[p, q]; A and B have zeros off / on their diagonal, so these minima are ≤ 0.
    lower = rho + reduction.same_rows[:, None] * a.min(axis=1) + reduction.diff_rows[:, None] * b.min(axis=1)
    shift = np.maximum(0.0, -lower.min(axis=1))
    init_shift = np.maximum(0.0, -rho.min(axis=1))
    return Coefficients(rho=rho, pair=pair, shift=shift, init_shift=init_shift,
                        rho_shifted=rho + shift[:, None], shift_total=float(shift.sum()), a=a, b=b, lower=lower)


def initial_mu(coef: Coefficients):
    """μ⁰ = normalised (shifted) reduced unaries (Algorithm 5, line 2); uniform where a node's unaries are all 0."""
    raised = coef.rho + coef.init_shift[:, None]
    total = raised @ _ONES
    flat = total <= 0
    raised[flat], total[flat] = 1.0, N_CLASSES
    return raised / total[:, None]


def fixed_point_step(reduction: Reduction, coef: Coefficients, mu) -> Step:
    """One update of Eq. 3.18/3.19 for all reduced nodes at once (a node with μ·q ≤ 0 keeps its μ)."""
    mu = np.ascontiguousarray(mu, dtype=np.float64)
    w = len(mu)
    step = Step(mu_next=np.empty((w, N_CLASSES)), q=np.empty((w, N_CLASSES)), norm=np.empty(w),
                coupled=np.empty((w, len(coef.pair))))
    coupling = reduction.coupling
    fixed_point_kernel.kernels().step_into(coupling.indptr, coupling.indices, coupling.data, coef.pair,
                                           coef.rho_shifted, mu, step.mu_next, step.q, step.norm, step.coupled,
                                           np.empty((w, N_CLASSES)))
    return step


def relaxed_value(coef: Coefficients, mu, step: Step) -> float:
    """J(μ) from the step taken at μ: ½(ρ·μ + μ·q − Σc), since μ·(SμA + DμB) = μ·q − ρ·μ − c."""
    return 0.5 * (float((coef.rho * mu).sum()) + float(step.norm.sum()) - coef.shift_total)


def solve_relaxed(problem, theta, pairwise: str = "constant", constrained: bool = True,
                  tol: float = 1e-4, max_iter: int = 200) -> RelaxedSolution:
    """Run the fixed-point iteration until J improves by less than tol·max(1, |J|) (or max_iter updates)."""
    theta = check_theta(theta)
    if not (np.isfinite(tol) and tol >= 0):
        raise ValueError(f"tol must be a finite number ≥ 0, got {tol!r}")
    if int(max_iter) != max_iter or max_iter < 1:
        raise ValueError(f"max_iter must be an integer ≥ 1, got {max_iter!r}")
    reduction = reduce_problem(problem, pairwise, constrained)
    coef = coefficients(reduction, theta)
    mu = initial_mu(coef)
    previous = -np.inf
    converged = False
    iterations = 0
    while True:
        step = fixed_point_step(reduction, coef, mu)
        value = relaxed_value(coef, mu, step)
        if value - previous <= tol * max(1.0, abs(value)):
            converged = True
            break
        if iterations == max_iter:
            break
        previous, mu = value, step.mu_next
        iterations += 1
    labels_reduced = mu.argmax(axis=1)
    return RelaxedSolution(mu=reduction.expand(mu), labels=labels_reduced[reduction.node], reduced_mu=mu,
                           relaxed_objective=value, iterations=iterations, converged=converged)


def solve_cqp(problem, theta, pairwise: str = "constant", **options) -> Solution:
    """CQP (Algorithm 5): the laser-constrained relaxation; every superpixel of a group gets one label."""
    return _solution(problem, theta, pairwise, True, options)


def solve_qp(problem, theta, pairwise: str = "constant", **options) -> Solution:
    """QP relaxation of Zhang et al.: the same solver without laser groups."""
    return _solution(problem, theta, pairwise, False, options)


def _solution(problem, theta, pairwise, constrained, options) -> Solution:
    relaxed = solve_relaxed(problem, theta, pairwise=pairwise, constrained=constrained, **options)
    value = objective(problem, theta, relaxed.labels, constrained=constrained, pairwise=pairwise)
    return Solution(labels=relaxed.labels, mu=relaxed.mu, objective=value,
                    iterations=relaxed.iterations, converged=relaxed.converged)


def check_theta(theta):
    """Θ as 21 float64 numbers, or a ValueError naming theta."""
    theta = np.asarray(theta, dtype=np.float64)
    if theta.shape != (N_THETA,) or not np.all(np.isfinite(theta)):
        raise ValueError(f"theta must be {N_THETA} finite numbers, got shape {theta.shape}")
    return theta
