"""The CQP fixed-point iteration (Eq. 3.18/3.19) and its reverse pass as compiled loops (numba): the numbers of
the numpy/scipy code they replace, bit for bit, without its per-call overhead.

On a frame's reduced problem (w × 7 arrays, w a few hundred) one numpy or scipy call costs more than its
arithmetic; the loss's 25 unrolled iterations and their adjoint made ~500 such calls per learner update. Here
each runs in one call, in the same floating-point order: the sparse coupling product as scipy's csr_matvecs
(each row from 0, its stored entries in order), the 7×7 pair products and the sums over the 7 labels through
the same BLAS calls numpy makes (np.dot), everything else elementwise. tests/test_crf_kernel.py holds them to
the numpy code they replace.
"""
from __future__ import annotations

import threading
from types import SimpleNamespace

import numpy as np

from cqp_env.core.classes import N_CLASSES as N  # a compile-time constant: the label loops unroll

# numba is imported inside `kernels`: it takes a second to load, and `cqp-env --help` imports the crf
KERNELS = ("couple_into", "step_into", "unroll", "adjoint")
_COMPILED: list = []  # the namespace of compiled kernels, once built
_LOCK = threading.Lock()


def kernels() -> SimpleNamespace:
    """The loops below compiled (on first use; numba caches them on disk). Each replaces its Python source in
    this module, so that a kernel calling another is compiled against the compiled callee."""
    if not _COMPILED:
        with _LOCK:
            if not _COMPILED:
                import numba

                scope = globals()
                for name in KERNELS:
                    scope[name] = numba.njit(cache=True, nogil=True, error_model="numpy")(scope[name])
                _COMPILED.append(SimpleNamespace(**{name: scope[name] for name in KERNELS}))
    return _COMPILED[0]


def couple_into(indptr, indices, data, x, out):
    """out = coupling @ x for a CSR coupling (n_rows × w) and x (w × 7), out (n_rows × 7), as scipy computes it:
    each row's 7 sums from 0, the row's stored entries added in order (held in registers, hence 7 names)."""
    for i in range(len(indptr) - 1):
        s0 = s1 = s2 = s3 = s4 = s5 = s6 = 0.0
        for jj in range(indptr[i], indptr[i + 1]):
            a, j = data[jj], indices[jj]
            s0 += a * x[j, 0]
            s1 += a * x[j, 1]
            s2 += a * x[j, 2]
            s3 += a * x[j, 3]
            s4 += a * x[j, 4]
            s5 += a * x[j, 5]
            s6 += a * x[j, 6]
        out[i, 0], out[i, 1], out[i, 2], out[i, 3], out[i, 4], out[i, 5], out[i, 6] = s0, s1, s2, s3, s4, s5, s6


def step_into(indptr, indices, data, pair, rho_shifted, mu, mu_next, q, norm, coupled, scratch):
    """One update of all reduced nodes (cqp.fixed_point_step), written into mu_next, q, norm and coupled:
    q = couple(μ) @ pair + (ρ + c), μ' = μ ⊙ q / (μ·q), a node with μ·q ≤ 0 keeping its μ (scratch: w × 7)."""
    size = mu.size
    couple_into(indptr, indices, data, mu, coupled.reshape(coupled.size // N, N))
    np.dot(coupled, pair, q)
    flat_q, flat_next, flat_mu = q.reshape(size), mu_next.reshape(size), mu.reshape(size)
    flat_rho = rho_shifted.reshape(size)
    for i in range(size):
        flat_q[i] += flat_rho[i]
        flat_next[i] = flat_mu[i] * flat_q[i]
    np.dot(mu_next, np.ones(N), norm)
    for r in range(len(mu)):  # each node's divisor laid out for the flat (vectorised) division
        divisor_r = 1.0 if norm[r] <= 0 else norm[r]
        for p in range(N):
            scratch[r, p] = divisor_r
    flat_divisor = scratch.reshape(size)
    for i in range(size):
        flat_next[i] /= flat_divisor[i]
    for r in range(len(mu)):
        if norm[r] <= 0:  # q = 0 on the node's whole support: nothing to move towards
            mu_next[r] = mu[r]


def unroll(indptr, indices, data, pair, rho_shifted, mu0, mu_tape, q_tape, norm_tape, coupled_tape):
    """len(mu_tape) updates from μ⁰, iterate k's step written into slot k of the tapes."""
    mu, scratch = mu0, np.empty(mu0.shape)
    for k in range(len(mu_tape)):
        step_into(indptr, indices, data, pair, rho_shifted, mu, mu_tape[k], q_tape[k], norm_tape[k], coupled_tape[k],
                  scratch)
        mu = mu_tape[k]


def adjoint(indptr, indices, data, pair, mu0, mu_tape, q_tape, norm_tape, coupled_tape, grad, grad_rho,
            grad_pair):
    """Reverse pass of `unroll`: grad holds dL/dμ_K on entry and dL/dμ⁰ on return; the gradients with respect to
    ρ + c (grad_rho) and to pair (grad_pair) are added into. A node with μ·q ≤ 0 passed its μ on unchanged."""
    w, size = len(grad), grad.size
    ones = np.ones(N)
    scratch, divisor, grad_v, grad_q, back = (np.empty((w, N)), np.empty((w, N)), np.empty((w, N)), np.empty((w, N)),
                                              np.empty((w, N)))
    inner, pair_part = np.empty(w), np.empty(grad_pair.shape)
    coupled_back = np.empty(coupled_tape[0].shape)
    flat_grad, flat_scratch, flat_divisor = grad.reshape(size), scratch.reshape(size), divisor.reshape(size)
    flat_v, flat_q_grad, flat_back = grad_v.reshape(size), grad_q.reshape(size), back.reshape(size)
    flat_rho = grad_rho.reshape(size)
    for k in range(len(mu_tape) - 1, -1, -1):
        mu = mu0 if k == 0 else mu_tape[k - 1]
        norm, flat_mu = norm_tape[k], mu.reshape(size)
        flat_next, flat_q = mu_tape[k].reshape(size), q_tape[k].reshape(size)
        for i in range(size):
            flat_scratch[i] = flat_grad[i] * flat_next[i]
        np.dot(scratch, ones, inner)
        for r in range(w):
            divisor_r = 1.0 if norm[r] <= 0 else norm[r]
            for p in range(N):
                grad_v[r, p] = grad[r, p] - inner[r]
                divisor[r, p] = divisor_r
        for i in range(size):
            flat_v[i] /= flat_divisor[i]
        for r in range(w):
            if norm[r] <= 0:  # a stuck node's μ' = μ: the identity map
                grad_v[r] = 0.0
        for i in range(size):
            flat_q_grad[i] = flat_v[i] * flat_mu[i]
            flat_rho[i] += flat_q_grad[i]
        np.dot(coupled_tape[k].T, grad_q, pair_part)
        grad_pair += pair_part
        couple_into(indptr, indices, data, grad_q, coupled_back.reshape(coupled_back.size // N, N))
        np.dot(coupled_back, pair, back)
        for i in range(size):
            flat_scratch[i] = flat_v[i] * flat_q[i] + flat_back[i]
        for r in range(w):
            if norm[r] <= 0:  # the identity map passes the node's gradient on
                for p in range(N):
                    scratch[r, p] += grad[r, p]
        flat_grad[:] = flat_scratch
