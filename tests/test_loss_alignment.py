"""The loss terms against the thesis's equations read literally: a CQP that reproduces the planted truth pays
exactly the closed form of Eq. 4.6 (reference class weights, one-hot z) and Eq. 4.7 (the "not class p" sets
built here from the sensor fields, Eq. 4.7c–f); and the data term ignores positive scaling of any Θ."""
import dataclasses

import numpy as np
import pytest

from cqp_env.core.classes import GROUND, N_CLASSES, PEDESTRIAN, SKY, VEHICLE
from cqp_env.crf import LossWeights, loss, random_problem, solve

TABLE = LossWeights()
ZERO = (0.0,) * N_CLASSES
AGREE_ONLY = LossWeights(alpha=ZERO, lam=TABLE.lam, lam_laser=0.0, reg=0.0)
DIFFER_ONLY = LossWeights(alpha=TABLE.alpha, lam=ZERO, lam_laser=0.0, reg=0.0)


def confident_problem(seed):
    """Sharp, noise-free classifiers and pure laser segments, so the unary argmax is the planted truth; then
    a fifth of the references moved to another class (the sensor fields, hence the unaries, are left alone)."""
    problem = random_problem(300, seed=seed, strength=8.0, noise=0.0, confusion=0.0, purity=1.0, fcn_false=0.0,
                             reference_correct=1.0)
    rng = np.random.default_rng(seed)
    agree = problem.agree.copy()
    moved = np.flatnonzero((agree >= 0) & (rng.random(problem.m) < 0.2))
    agree[moved] = (agree[moved] + rng.integers(1, N_CLASSES - 1, len(moved))) % (N_CLASSES - 1)
    return dataclasses.replace(problem, agree=agree)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_cqp_that_reproduces_the_truth_pays_the_closed_form_of_eq_4_6_and_4_7(seed):
    problem = confident_problem(seed)
    theta = np.r_[np.ones(N_CLASSES), np.full(2 * N_CLASSES, 1e-4)]  # unaries rule: μ ∝ ψ^(iterations+1)
    assert np.array_equal(solve(problem, theta).labels, problem.gt)
    lam, alpha = np.asarray(TABLE.lam), np.asarray(TABLE.alpha)
    # Eq. 4.6: ‖e_gt − e_z‖² = 2 on a wrong reference, weighted by the reference's class z
    referenced = problem.agree >= 0
    wrong = referenced & (problem.agree != problem.gt)
    agree = 2.0 * lam[problem.agree[wrong]].sum()
    assert wrong.any() and referenced.sum() > wrong.sum()
    # Eq. 4.7c–f from the sensor fields: μ_kp = 1 exactly where the truth is the excluded class p
    excluded = {PEDESTRIAN: problem.fcn != PEDESTRIAN, GROUND: problem.laser_hit & ~problem.on_ground,
                SKY: problem.laser_hit, VEHICLE: problem.fcn != VEHICLE}
    differ = sum(alpha[p] * np.sum(members & (problem.gt == p)) for p, members in excluded.items())
    assert differ > 0
    assert loss(problem, theta, AGREE_ONLY) == pytest.approx(agree, rel=1e-6)
    assert loss(problem, theta, DIFFER_ONLY) == pytest.approx(differ, rel=1e-6)


def test_data_term_is_invariant_to_positive_scaling_of_a_mixed_sign_theta():
    """The per-node shift of q for negative Θ is positively homogeneous, so cΘ (c > 0) segments and scores as Θ."""
    problem = random_problem(200, seed=4)
    theta = np.random.default_rng(3).normal(0.3, 1.0, 21)
    assert (theta < 0).sum() >= 5
    weights = LossWeights(reg=0.0)
    value = loss(problem, theta, weights)
    for c in (0.05, 0.5, 4.0):
        assert loss(problem, c * theta, weights) == pytest.approx(value, rel=1e-10)
        assert np.array_equal(solve(problem, c * theta).labels, solve(problem, theta).labels)
    assert loss(problem, -theta, weights) != pytest.approx(value, rel=1e-3)
