"""The self-supervised loss of Eq. 4.6–4.10 on the unrolled CQP, and its gradient with respect to Θ.

l = l_agree + l_differ + l_laser + reg·‖exp Θ‖², with μ the relaxed CQP solution after a FIXED number of
fixed-point iterations, so the loss is a smooth function of Θ. Per term:

- l_agree (4.6):  Σ_k λ_{z_k} ‖μ_k − e_{z_k}‖² over superpixels with a reference label z_k (`agree`).
- l_differ (4.7): Σ_k Σ_p α_p [k ∈ S_p] μ_kp², i.e. ‖μ_k ⊙ z_k^b‖² with the "not class p" sets (`differ`).
- l_laser (4.8):  λ_l Σ_groups Σ ‖μ_k − μ_k'‖² over consecutive members k, k' of a group taken in
  increasing superpixel index. With the laser constraints enforced (CQP) all members share one μ and the
  term is 0; it acts when the loss is taken on the unconstrained QP (constrained=False).
- the regulariser of Eq. 4.10 is added once per call, whatever the number of problems. How much of it a
  per-frame step of Algorithm 6 carries is `LossWeights.reg_share` (`step_weights`): `step` the whole
  regulariser at every step, `window` 1/B of it (a window's B steps add up to one, as Eq. 4.10 has one
  regulariser for a sum over frames), `seen` 1/N over the N frames seen so far.

Gradients: "autodiff" is the exact reverse-mode gradient of the unrolled solver, a hand-written adjoint
that stores the forward iterates (about two forward passes; checked against torch autograd in the
tests); "fd" is central finite differences, 42 loss evaluations, as in the thesis.
"""
from __future__ import annotations

import threading
import weakref
from dataclasses import dataclass, fields, replace

import numpy as np
import scipy.sparse as sp

from cqp_env.core.classes import N_CLASSES, N_THETA
from cqp_env.crf import fixed_point_kernel
from cqp_env.crf.cqp import check_theta, coefficients, initial_mu
from cqp_env.crf.reduction import Reduction, reduce_problem
from cqp_env.core.problem import FrameProblem

GRADIENTS = ("autodiff", "fd")
_ONES = np.ones(N_CLASSES)  # row sums as a matrix product (faster than .sum(axis=1) on m×7)
_TARGETS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
_WORKSPACE = threading.local()  # per thread: the tape's buffers, kept from call to call (see _tape)
_KEEP_BYTES = 64 * 2**20        # tapes up to this size stay allocated (m = 1600, 25 iterations: ~4 MB)
REG_SHARES = ("step", "window", "seen")


@dataclass(frozen=True)
class LossWeights:
    """Weights of the loss terms, Table 4.1 by default: α (l_differ), λ (l_agree), λ_l (l_laser), reg (Eq. 4.10),
    and the share of the regulariser a per-frame step carries (`reg_share`, one per window by default)."""

    alpha: tuple = (0.47, 8.00, 0.0, 0.0, 0.20, 0.30, 0.0)
    lam: tuple = (1.50, 0.47, 0.50, 0.75, 0.50, 3.00, 0.0)
    lam_laser: float = 2.00
    reg: float = 1.0
    reg_share: str = "window"

    def __post_init__(self):
        for name in ("alpha", "lam"):
            value = np.asarray(getattr(self, name), dtype=np.float64)
            if value.shape != (N_CLASSES,) or not np.all(np.isfinite(value)) or np.any(value < 0):
                raise ValueError(f"LossWeights.{name} must be {N_CLASSES} finite numbers ≥ 0, got {getattr(self, name)!r}")
            object.__setattr__(self, name, tuple(float(v) for v in value))
        for name in ("lam_laser", "reg"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float, np.floating, np.integer)) and np.isfinite(value) and value >= 0):
                raise ValueError(f"LossWeights.{name} must be a finite number ≥ 0, got {value!r}")
            object.__setattr__(self, name, float(value))
        if self.reg_share not in REG_SHARES:
            raise ValueError(f"LossWeights.reg_share must be one of {', '.join(REG_SHARES)}, got {self.reg_share!r}")

    def step_weights(self, window: int, seen: int) -> "LossWeights":
        """The weights of one per-frame step: reg scaled to the step's share of Eq. 4.10's one regulariser,
        for a window of `window` steps when `seen` frames have been seen (the result's share is `step`)."""
        if int(window) < 1 or int(seen) < 1:
            raise ValueError(f"window and seen must be ≥ 1, got window={window!r}, seen={seen!r}")
        share = {"step": 1.0, "window": 1.0 / int(window), "seen": 1.0 / int(seen)}[self.reg_share]
        return replace(self, reg=self.reg * share, reg_share="step")

    @classmethod
    def from_mapping(cls, mapping) -> "LossWeights":
        """Build from a dict (e.g. a scenario's settings); unknown keys are an error naming them."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(mapping) - known)
        if unknown:
            raise ValueError(f"LossWeights: unknown keys {unknown}, expected some of {sorted(known)}")
        return cls(**mapping)


@dataclass(frozen=True)
class _Targets:
    """Weight-free per-reduced-node sums of the reference sets, and the laser pairs across reduced nodes."""

    agree_count: np.ndarray   # (w, 7) members with reference label p
    differ_count: np.ndarray  # (w, 7) members in S_p of S_differ
    pairs: sp.csr_matrix      # (n_pairs, w) rows e_a − e_b of consecutive group members on different nodes


def loss(problems, theta, weights: LossWeights | None = None, pairwise: str = "constant",
         iterations: int = 25, constrained: bool = True) -> float:
    """The loss of Eq. 4.10 summed over one FrameProblem or a list of them."""
    problems, theta, weights = _arguments(problems, theta, weights, iterations)
    total = sum(_forward(p, theta, weights, pairwise, iterations, constrained, keep=False)[0] for p in problems)
    return float(total + _regulariser(theta, weights))


def loss_and_grad(problems, theta, gradient: str = "autodiff", weights: LossWeights | None = None,
                  pairwise: str = "constant", iterations: int = 25, fd_step: float = 1e-5,
                  constrained: bool = True):
    """(loss, ∇Θ loss (21,)) summed over the given problems; gradient "autodiff" (exact) or "fd" (central)."""
    if gradient not in GRADIENTS:
        raise ValueError(f"gradient must be one of {GRADIENTS}, got {gradient!r}")
    problems, theta, weights = _arguments(problems, theta, weights, iterations)
    if gradient == "fd":
        if not (np.isfinite(fd_step) and fd_step > 0):
            raise ValueError(f"fd_step must be a finite number > 0, got {fd_step!r}")
        value = loss(problems, theta, weights, pairwise, iterations, constrained)
        grad = np.empty(N_THETA)
        for i in range(N_THETA):
            step = np.zeros(N_THETA)
            step[i] = fd_step
            grad[i] = (loss(problems, theta + step, weights, pairwise, iterations, constrained)
                       - loss(problems, theta - step, weights, pairwise, iterations, constrained)) / (2 * fd_step)
        return value, grad
    value, grad = _regulariser(theta, weights), 2.0 * weights.reg * np.exp(2.0 * theta)
    for problem in problems:
        part, tape = _forward(problem, theta, weights, pairwise, iterations, constrained, keep=True)
        value += part
        grad += _backward(tape)
    return float(value), grad


def _arguments(problems, theta, weights, iterations):
    """Validate the common arguments; one FrameProblem becomes a list of one."""
    if isinstance(problems, FrameProblem):
        problems = [problems]
    problems = list(problems)
    for index, problem in enumerate(problems):
        if not isinstance(problem, FrameProblem):
            raise TypeError(f"problems[{index}] must be a FrameProblem, got {type(problem).__name__}")
    if int(iterations) != iterations or iterations < 1:
        raise ValueError(f"iterations must be an integer ≥ 1, got {iterations!r}")
    weights = LossWeights() if weights is None else weights
    if not isinstance(weights, LossWeights):
        raise TypeError(f"weights must be a LossWeights, got {type(weights).__name__}")
    return problems, check_theta(theta), weights


def _regulariser(theta, weights):
    """reg·‖exp Θ‖² of Eq. 4.10."""
    return weights.reg * float(np.exp(2.0 * theta).sum())


def _targets(reduction: Reduction, problem) -> _Targets:
    """The reference sets and laser pairs summed into the reduced nodes (cached with the reduction)."""
    cached = _TARGETS.get(reduction)
    if cached is None:
        onehot = np.zeros((problem.m, N_CLASSES))
        has = problem.agree >= 0
        onehot[np.flatnonzero(has), problem.agree[has]] = 1.0
        agree_count = reduction.members @ onehot
        differ_count = reduction.members @ problem.differ.astype(np.float64)
        grouped = np.flatnonzero(problem.group >= 0)
        members = grouped[np.argsort(problem.group[grouped], kind="stable")]
        consecutive = problem.group[members[:-1]] == problem.group[members[1:]]
        a, b = reduction.node[members[:-1][consecutive]], reduction.node[members[1:][consecutive]]
        apart = a != b
        a, b = a[apart], b[apart]
        n = len(a)
        pairs = sp.csr_matrix((np.concatenate([np.ones(n), -np.ones(n)]),
                               (np.concatenate([np.arange(n), np.arange(n)]), np.concatenate([a, b]))),
                              shape=(n, reduction.w))
        cached = _TARGETS[reduction] = _Targets(agree_count, differ_count, pairs)
    return cached


def _tape(iterations: int, w: int, width: int) -> dict:
    """The unrolled solver's iterates for w nodes in this thread's buffers: per iteration μ_next, q, μ·q and
    couple(μ) (width columns), each as an (iterations, w, …) array.

    A fresh tape per call would be ~4 MB of new memory each time at m = 1600, and the page faults of
    first touching it cost about as much as the adjoint's arithmetic; the buffers only grow, so they are
    touched once. Tapes larger than _KEEP_BYTES are allocated per call and not kept.
    The tape is valid until the next call in the same thread."""
    shapes = {"mu_next": (iterations, w, N_CLASSES), "q": (iterations, w, N_CLASSES),
              "norm": (iterations, w), "coupled": (iterations, w, width)}
    sizes = {name: int(np.prod(shape)) for name, shape in shapes.items()}
    keep = 8 * sum(sizes.values()) <= _KEEP_BYTES
    buffers = getattr(_WORKSPACE, "buffers", {}) if keep else {}
    for name, size in sizes.items():
        if len(buffers.get(name, ())) < size:
            buffers[name] = np.empty(size)
    if keep:
        _WORKSPACE.buffers = buffers
    return {name: buffers[name][:sizes[name]].reshape(shape) for name, shape in shapes.items()}


def _forward(problem, theta, weights, pairwise, iterations, constrained, keep):
    """Loss of one problem on the unrolled solver, and (if keep) the tape the adjoint needs."""
    reduction = reduce_problem(problem, pairwise, constrained)
    targets = _targets(reduction, problem)
    coef = coefficients(reduction, theta)
    lam, alpha = np.asarray(weights.lam), np.asarray(weights.alpha)
    agree_w = targets.agree_count * lam                       # T: λ per reference, by label
    per_node = agree_w @ _ONES                                # Λ_r = Σ_k λ_{z_k}
    quadratic = per_node[:, None] + targets.differ_count * alpha
    mu0 = initial_mu(coef)
    tape = _tape(iterations, reduction.w, len(coef.pair))
    coupling = reduction.coupling
    fixed_point_kernel.kernels().unroll(coupling.indptr, coupling.indices, coupling.data, coef.pair,
                                        coef.rho_shifted, mu0, tape["mu_next"], tape["q"], tape["norm"],
                                        tape["coupled"])
    mu = tape["mu_next"][-1]
    value = ((quadratic * mu - 2.0 * agree_w) * mu).sum() + per_node.sum()
    laser = targets.pairs.shape[0] > 0  # no pairs across reduced nodes under the laser constraints: l_laser = 0
    if laser:
        diff = targets.pairs @ mu
        value += weights.lam_laser * (diff * diff).sum()
    if not keep:
        return float(value), None
    grad_mu = 2.0 * (quadratic * mu - agree_w)
    if laser:
        grad_mu += 2.0 * weights.lam_laser * (targets.pairs.T @ diff)
    return float(value), (reduction, coef, mu0, tape, grad_mu)


def _backward(tape):
    """Reverse pass of the unrolled fixed-point iteration: dL/dΘ from dL/dμ_K."""
    reduction, coef, mu0, iterates, grad = tape
    grad_rho = np.zeros_like(coef.rho)
    grad_pair = np.zeros_like(coef.pair)
    grad = grad.copy()  # dL/dμ_K on entry, dL/dμ⁰ once the adjoint has run
    coupling = reduction.coupling
    fixed_point_kernel.kernels().adjoint(coupling.indptr, coupling.indices, coupling.data, coef.pair, mu0,
                                         iterates["mu_next"], iterates["q"], iterates["norm"], iterates["coupled"],
                                         grad, grad_rho, grad_pair)
    grad_shift = grad_rho @ _ONES  # q = ρ + c·1 + …
    # μ⁰ = (ρ + c⁰) / Σ(ρ + c⁰) (uniform where Σ = 0, a constant: no gradient there)
    total = (coef.rho + coef.init_shift[:, None]) @ _ONES
    flat = total <= 0
    grad_raised = (grad - ((grad * mu0) @ _ONES)[:, None]) / np.where(flat, 1.0, total)[:, None]
    grad_raised[flat] = 0.0
    grad_rho += grad_raised
    grad_init_shift = grad_raised @ _ONES
    return _theta_gradient(reduction, coef, grad_rho, grad_pair, grad_shift, grad_init_shift)


def _theta_gradient(reduction, coef, grad_rho, grad_pair, grad_shift, grad_init_shift):
    """Chain the gradients of ρ, the pair matrix and the shifts c, c⁰ (piecewise linear in Θ) to Θ."""
    grad_a, grad_b = (g.copy() for g in reduction.pair_gradient(grad_pair))
    grad_rho = grad_rho.copy()
    active = np.flatnonzero(coef.shift > 0)
    if len(active):  # none when Θ ≥ 0 (cqp.coefficients)
        a, b, lower = coef.a, coef.b, coef.lower  # c_r = −min_p lower_rp where positive
        grad_lower = np.zeros_like(lower)
        grad_lower[active, lower[active].argmin(axis=1)] = -grad_shift[active]
        grad_rho += grad_lower
        classes = np.arange(N_CLASSES)
        # min_q A_pq = min(0, A_pp) and min_q B_pq = B_pq* (B_pp = 0 is a constant, dropped below)
        grad_a[classes, classes] += np.where(np.diag(a) < 0, reduction.same_rows @ grad_lower, 0.0)
        grad_b[classes, b.argmin(axis=1)] += reduction.diff_rows @ grad_lower
    active = np.flatnonzero(coef.init_shift > 0)
    grad_rho[active, coef.rho[active].argmin(axis=1)] -= grad_init_shift[active]
    grad_unary = (reduction.unary * grad_rho).sum(axis=0)
    grad_on = 2.0 * np.diag(grad_a)
    symmetric = grad_b + grad_b.T
    grad_off = symmetric.sum(axis=1) - np.diag(symmetric)  # B_pq = off_p + off_q for p ≠ q
    return np.concatenate([grad_unary, grad_on, grad_off])
