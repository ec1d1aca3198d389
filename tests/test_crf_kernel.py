"""The compiled fixed-point iteration and its reverse pass (crf.fixed_point_kernel) give the numbers of the
numpy/scipy code they replaced, bit for bit: that code is kept here as the reference (same signatures), held to
the kernels on single steps, on whole losses and gradients, and on a learner's run of 60 frames."""
import importlib
from types import SimpleNamespace

import numpy as np
import pytest
import scipy.sparse as sp

import learners
from cqp_env.core.problem import FrameProblem
from cqp_env.crf import loss_and_grad, random_problem, solve_relaxed
from cqp_env.crf.cqp import coefficients, fixed_point_step, initial_mu
from cqp_env.crf.reduction import reduce_problem
from cqp_env.online.env import SegmentationStream

kernel = importlib.import_module("cqp_env.crf.fixed_point_kernel")
ONES = np.ones(7)


def csr(indptr, indices, data, width):
    return sp.csr_matrix((data, indices, indptr), shape=(len(indptr) - 1, width))


def reference_step(indptr, indices, data, pair, rho_shifted, mu, mu_next, q, norm, coupled, scratch):
    """cqp.fixed_point_step as numpy and scipy computed it."""
    coupled[...] = (csr(indptr, indices, data, len(mu)) @ mu).reshape(coupled.shape)
    np.matmul(coupled, pair, out=q)
    q += rho_shifted
    np.multiply(mu, q, out=mu_next)
    np.matmul(mu_next, ONES, out=norm)
    stuck = norm <= 0
    np.divide(mu_next, np.where(stuck, 1.0, norm)[:, None], out=mu_next)
    mu_next[stuck] = mu[stuck]


def reference_unroll(indptr, indices, data, pair, rho_shifted, mu0, mu_tape, q_tape, norm_tape, coupled_tape):
    mu = mu0
    for k in range(len(mu_tape)):
        reference_step(indptr, indices, data, pair, rho_shifted, mu, mu_tape[k], q_tape[k], norm_tape[k],
                       coupled_tape[k], None)
        mu = mu_tape[k]


def reference_adjoint(indptr, indices, data, pair, mu0, mu_tape, q_tape, norm_tape, coupled_tape, grad, grad_rho,
                      grad_pair):
    """The reverse pass as loss._backward computed it with numpy and scipy."""
    coupling = csr(indptr, indices, data, len(grad))
    for k in range(len(mu_tape) - 1, -1, -1):
        mu = mu0 if k == 0 else mu_tape[k - 1]
        norm = norm_tape[k]
        stuck = norm <= 0
        grad_v = (grad - ((grad * mu_tape[k]) @ ONES)[:, None]) / np.where(stuck, 1.0, norm)[:, None]
        grad_v[stuck] = 0.0
        passed = grad[stuck]
        grad_q = grad_v * mu
        grad_pair += coupled_tape[k].T @ grad_q
        grad_rho += grad_q
        back = (coupling @ grad_q).reshape(coupled_tape[k].shape) @ pair
        grad[...] = grad_v * q_tape[k] + back
        grad[stuck] += passed


@pytest.fixture
def reference_path(monkeypatch):
    """Swap the compiled kernels for the reference code (the solver and the loss look them up at each call)."""
    reference = SimpleNamespace(step_into=reference_step, unroll=reference_unroll, adjoint=reference_adjoint)
    return lambda: monkeypatch.setattr(kernel, "kernels", lambda: reference)


def with_stuck_node():
    """A superpixel with zero unaries and no edges: q = 0 on it, the node keeps its μ."""
    base = random_problem(60, seed=1, coverage=0.0)
    unary = base.unary.copy()
    unary[0] = 0.0
    keep = (base.edges != 0).all(axis=1)
    return FrameProblem(unary=unary, edges=base.edges[keep], dissim=base.dissim[keep], group=base.group,
                        laser_hit=base.laser_hit, on_ground=base.on_ground, fcn=base.fcn, plda=base.plda,
                        agree=base.agree, differ=base.differ, gt=base.gt, size=base.size)


PROBLEMS = [random_problem(300, seed=2), random_problem(1600, seed=0), with_stuck_node()]
THETAS = [np.ones(21), np.random.default_rng(11).uniform(0.3, 2.0, 21),
          np.where(np.arange(21) % 5 == 0, -0.7, 1.1)]  # negative entries: the shifted update


def results(problem, theta, pairwise, constrained):
    relaxed = solve_relaxed(problem, theta, pairwise=pairwise, constrained=constrained)
    return [*loss_and_grad(problem, theta, pairwise=pairwise, constrained=constrained, iterations=12),
            relaxed.reduced_mu, relaxed.relaxed_objective, relaxed.iterations]


@pytest.mark.parametrize("pairwise", ["constant", "contrast"])
@pytest.mark.parametrize("constrained", [True, False])
def test_kernels_give_the_numpy_results_bit_for_bit(reference_path, pairwise, constrained):
    compiled = [results(p, theta, pairwise, constrained) for p in PROBLEMS for theta in THETAS]
    reference_path()
    for case, (problem, theta) in zip(compiled, [(p, t) for p in PROBLEMS for t in THETAS]):
        for got, want in zip(case, results(problem, theta, pairwise, constrained)):
            assert np.array_equal(got, want)


def test_a_step_with_a_stuck_node_keeps_its_mu():
    problem = with_stuck_node()
    reduction = reduce_problem(problem)
    coef = coefficients(reduction, np.ones(21))
    mu = initial_mu(coef)
    step = fixed_point_step(reduction, coef, mu)
    stuck = step.norm <= 0
    assert stuck.sum() == 1 and np.array_equal(step.mu_next[stuck], mu[stuck])
    assert np.allclose(step.mu_next.sum(axis=1), 1.0)


def learner_run(frames: int = 60):
    """Algorithm 6 with AdaGrad over `frames` frames of m = 200 (B = 10): per-frame accuracy and the final Θ."""
    scenario = {"name": "kernel", "segments": [{"name": "a", "problems": {"m": 200}, "frames": frames, "seed": 3}],
                "env": {"B": 10, "gradient": "autodiff"}}
    env = SegmentationStream(scenario)
    obs, _ = env.reset(seed=0)
    learner = learners.make("adagrad")
    learner.reset(obs["theta"])
    accuracy, done = [], False
    while not done:
        obs, _, terminated, truncated, info = env.step(learner.step(obs))
        done = terminated or truncated
        if "accuracy" in info:
            accuracy.append(info["accuracy"])
    return np.array(accuracy), obs["theta"]


def test_a_learner_run_is_unchanged_over_60_frames(reference_path):
    accuracy, theta = learner_run()
    reference_path()
    ref_accuracy, ref_theta = learner_run()
    assert len(accuracy) >= 55 and np.array_equal(accuracy, ref_accuracy)
    assert np.array_equal(theta, ref_theta) and not np.array_equal(theta, np.ones(21))
