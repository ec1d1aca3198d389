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
from llvmlite import ir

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
                scope["row_into"] = numba.extending.intrinsic(_row_into)
                for name in KERNELS:
                    scope[name] = numba.njit(cache=True, nogil=True, error_model="numpy")(scope[name])
                _COMPILED.append(SimpleNamespace(**{name: scope[name] for name in KERNELS}))
    return _COMPILED[0]


def _row_into(typingctx, start, stop, indices, data, x, out, i):
    """numba intrinsic row_into(start, stop, indices, data, x, out, i): out[i] = Σ_jj data[jj]·x[indices[jj]] over
    the stored entries start..stop of a CSR row, x and out C-contiguous with 7 columns. The 7 sums run side by
    side in one 8-lane vector (masked loads and store, the 8th lane unused), each as scipy does it: from 0, an
    entry at a time, a product then a sum (no fused multiply-add)."""
    from numba.core import cgutils, types

    if x.layout != "C" or out.layout != "C":
        return None  # rows are addressed as 7 consecutive numbers

    def codegen(context, builder, signature, args):
        start, stop, indices, data, x, out, i = args
        i64, i32, f64 = ir.IntType(64), ir.IntType(32), ir.DoubleType()
        vec = ir.VectorType(f64, 8)
        mask = ir.Constant(ir.VectorType(ir.IntType(1), 8), [1] * N + [0] * (8 - N))
        zero, align, width = ir.Constant(vec, [0.0] * 8), ir.Constant(i32, 8), ir.Constant(i64, N)
        load = cgutils.get_or_insert_function(builder.module, ir.FunctionType(
            vec, [vec.as_pointer(), i32, mask.type, vec]), "llvm.masked.load.v8f64.p0v8f64")
        store = cgutils.get_or_insert_function(builder.module, ir.FunctionType(
            ir.VoidType(), [vec, vec.as_pointer(), i32, mask.type]), "llvm.masked.store.v8f64.p0v8f64")
        pointers = [context.make_array(t)(context, builder, v).data
                    for t, v in zip(signature.args[2:6], (indices, data, x, out))]
        index_data, entry_data, x_data, out_data = pointers
        total = cgutils.alloca_once_value(builder, zero)
        start, stop, i = (builder.sext(v, i64) if v.type.width < 64 else v for v in (start, stop, i))
        with cgutils.for_range_slice(builder, start, stop, ir.Constant(i64, 1), inc=True) as (jj, _):
            j = builder.load(builder.gep(index_data, [jj]))
            j = builder.sext(j, i64) if j.type.width < 64 else j
            row = builder.bitcast(builder.gep(x_data, [builder.mul(j, width)]), vec.as_pointer())
            a = builder.insert_element(ir.Constant(vec, ir.Undefined), builder.load(builder.gep(entry_data, [jj])),
                                       ir.Constant(i32, 0))
            a = builder.shuffle_vector(a, ir.Constant(vec, ir.Undefined), ir.Constant(ir.VectorType(i32, 8), [0] * 8))
            term = builder.fmul(a, builder.call(load, [row, align, mask, zero]))
            builder.store(builder.fadd(builder.load(total), term), total)
        target = builder.bitcast(builder.gep(out_data, [builder.mul(i, width)]), vec.as_pointer())
        builder.call(store, [builder.load(total), target, align, mask])
        return context.get_dummy_value()

    return types.void(start, stop, indices, data, x, out, i), codegen


def couple_into(indptr, indices, data, x, out):
    """out = coupling @ x for a CSR coupling (n_rows × w) and x (w × 7), out (n_rows × 7), as scipy computes it:
    each row's 7 sums from 0, the row's stored entries added in order."""
    for i in range(len(indptr) - 1):
        row_into(indptr[i], indptr[i + 1], indices, data, x, out, i)  # an intrinsic: `kernels` defines it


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
