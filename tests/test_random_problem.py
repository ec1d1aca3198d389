"""random_problem: seeded, valid, near a real frame, and every knob does what it says (measured on the output)."""
import numpy as np
import pytest

from cqp_env.core.classes import GROUND, N_CLASSES, PEDESTRIAN, SKY, UNKNOWN, VEHICLE, VEGETATION
from cqp_env.crf import FrameProblem, random_problem
from cqp_env.crf.reduction import reduce_problem

ARRAYS = ("unary", "edges", "dissim", "group", "laser_hit", "on_ground", "fcn", "plda", "agree", "differ", "gt", "size")


def test_deterministic_for_a_seed_and_different_across_seeds():
    a, b, c = random_problem(500, seed=3), random_problem(500, seed=3), random_problem(500, seed=4)
    for name in ARRAYS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert not np.array_equal(a.gt, c.gt)
    assert a.meta == b.meta and a.meta["seed"] == 3


def test_default_problem_is_near_a_real_frame():
    problem = random_problem()
    assert isinstance(problem, FrameProblem) and problem.m == 1600
    degree = 2 * len(problem.edges) / problem.m
    reduced = reduce_problem(problem).w
    shares = np.bincount(problem.gt, minlength=N_CLASSES) / problem.m
    print(f"m=1600: mean degree {degree:.1f}, {problem.n_groups} groups, {reduced} reduced nodes, class shares {np.round(shares, 3)}")
    assert 8 <= degree <= 12
    assert 300 <= reduced <= 1200
    assert shares[GROUND] > 0.1 and shares[SKY] > 0.05
    assert 0.85 <= (problem.agree >= 0).mean() / 0.3 <= 1.0


def test_truth_is_spatially_coherent_and_dissim_marks_boundaries():
    problem = random_problem(1600, seed=1)
    i, j = problem.edges.T
    same = problem.gt[i] == problem.gt[j]
    random_pairs = np.random.default_rng(0).integers(0, problem.m, (5000, 2))
    assert same.mean() > 0.8 > (problem.gt[random_pairs[:, 0]] == problem.gt[random_pairs[:, 1]]).mean() + 0.3
    assert problem.dissim[~same].mean() > problem.dissim[same].mean() + 0.3


def test_sensors_are_consistent_with_the_truth():
    problem = random_problem(1600, seed=2)
    assert not problem.laser_hit[problem.gt == SKY].any() or (problem.agree[problem.gt == SKY] >= 0).any()
    assert np.all(problem.on_ground <= problem.laser_hit)
    fcn_on = problem.fcn >= 0
    assert np.isin(problem.gt[fcn_on], (PEDESTRIAN, VEHICLE)).mean() > 0.7
    np.testing.assert_array_equal(problem.differ[:, SKY], problem.laser_hit)
    np.testing.assert_array_equal(problem.differ[:, GROUND], problem.laser_hit & ~problem.on_ground)
    np.testing.assert_array_equal(problem.differ[:, PEDESTRIAN], problem.fcn != PEDESTRIAN)
    # Eq. 4.1: the unary is the pLDA posterior averaged with the FCN's vote where the FCN saw something
    vote = np.eye(N_CLASSES)[np.maximum(problem.fcn, 0)]
    expected = np.where(fcn_on[:, None], 0.5 * (problem.plda + vote), problem.plda)
    np.testing.assert_allclose(problem.unary, expected)
    # and Eq. 4.6's conditions hold on every reference
    agree = problem.agree
    assert np.all(problem.on_ground[agree == GROUND]) and not problem.laser_hit[agree == SKY].any()
    assert np.all(problem.fcn[agree == VEHICLE] == VEHICLE) and np.all(problem.laser_hit[agree == VEHICLE])
    assert not np.any(agree == UNKNOWN)


def wrong_argmax_share(problem, c):
    predicted = problem.plda.argmax(1)
    return np.mean((predicted == c) & (problem.gt != c))


def test_bias_on_a_class_raises_its_wrong_argmax_share():
    base = wrong_argmax_share(random_problem(1600, seed=5), VEGETATION)
    biased = wrong_argmax_share(random_problem(1600, seed=5, bias=[0, 0, 1.5, 0, 0, 0, 0]), VEGETATION)
    print(f"wrong argmax share of vegetation: {base:.3f} → {biased:.3f} with +1.5 logits")
    assert biased > base + 0.1


def test_noise_and_confusion_lower_classifier_accuracy():
    def accuracy(**knobs):
        problem = random_problem(1600, seed=6, **knobs)
        return (problem.plda.argmax(1) == problem.gt).mean()
    assert accuracy(noise=0.2, confusion=0.0) > accuracy() > accuracy(noise=2.0, confusion=0.3)


def test_coverage_and_segment_size_change_the_reduced_size():
    sizes = [reduce_problem(random_problem(1600, seed=7, coverage=c)).w for c in (0.0, 0.5, 1.0)]
    assert sizes[0] == 1600 and sizes[0] > sizes[1] > sizes[2]
    big = reduce_problem(random_problem(1600, seed=7, coverage=1.0, segment_size=200)).w
    assert big < sizes[2]
    ground = reduce_problem(random_problem(1600, seed=7, group_ground=True)).w
    assert ground < reduce_problem(random_problem(1600, seed=7)).w


def purity(problem):
    groups = np.unique(problem.group[problem.group >= 0])
    return np.mean([len(np.unique(problem.gt[problem.group == g])) == 1 for g in groups])


def test_purity_knob_controls_mixed_segments():
    assert purity(random_problem(1600, seed=8, purity=1.0)) == 1.0
    assert purity(random_problem(1600, seed=8, purity=0.5)) < purity(random_problem(1600, seed=8, purity=0.9)) < 1.0


def test_reference_share_and_correctness_knobs():
    problem = random_problem(1600, seed=9, reference_share=0.5, reference_correct=0.8)
    has = problem.agree >= 0
    assert has.mean() == pytest.approx(0.5, abs=0.01)
    assert (problem.agree[has] == problem.gt[has]).mean() == pytest.approx(0.8, abs=0.05)
    assert not (random_problem(200, seed=9, reference_share=0.0).agree >= 0).any()


def test_class_mix_changes_the_class_shares():
    more_cars = random_problem(1600, seed=10, class_mix=[1, 1, 1, 1, 1, 5, 1])
    base = random_problem(1600, seed=10)
    assert (more_cars.gt == VEHICLE).mean() > (base.gt == VEHICLE).mean()


@pytest.mark.parametrize("knobs, name", [
    (dict(m=0), "m"), (dict(coverage=1.5), "coverage"), (dict(purity=-0.1), "purity"),
    (dict(bias=[1, 2]), "bias"), (dict(class_mix=[0] * 7), "class_mix"), (dict(noise=-1), "noise"),
    (dict(regions=0), "regions"), (dict(reference_correct=2), "reference_correct"),
])
def test_bad_knobs_are_named(knobs, name):
    with pytest.raises(ValueError, match=name):
        random_problem(**{"m": 100, **knobs})


def test_tiny_problems_are_valid():
    for m in (1, 2, 3, 12):
        problem = random_problem(m, seed=0)
        assert problem.m == m and reduce_problem(problem).w <= m
