"""Signal quality: the references' area shares, accuracies and S_differ errors equal a per-superpixel count, the
loss oracle's share of the headroom is NaN without headroom, the sampled Θs are the documented ones and the rank
correlation is scipy's Spearman ρ of −loss and accuracy."""
import doctest
import json

import numpy as np
import pytest
from scipy.stats import spearmanr

from cqp_env.core.classes import CLASS_NAMES, N_CLASSES, N_THETA, initial_theta
from cqp_env.crf import LossWeights, random_problem
from cqp_env import signal_quality
from cqp_env.oracle import OracleBudget, class_weights, fit_oracle, loss_oracle, segment_signal
from cqp_env.signal_quality import LINE_POINTS, headroom_share, rank_agreement, reference_quality, sample_thetas


def brute_force(problems, truth):
    """The same figures counted superpixel by superpixel, class by class."""
    labelled, referenced, right = 0.0, 0.0, 0.0
    per_class = np.zeros((N_CLASSES, 2))   # reference area, right
    in_set = np.zeros((N_CLASSES, 2))      # area in S_p, of it ground truth p
    for problem, weights in zip(problems, truth):
        for k in range(problem.m):
            for c in range(N_CLASSES):
                w = weights[k, c]
                labelled += w
                if problem.agree[k] >= 0:
                    referenced += w
                    per_class[problem.agree[k], 0] += w
                    if problem.agree[k] == c:
                        right += w
                        per_class[c, 1] += w
                for p in range(N_CLASSES):
                    if problem.differ[k, p]:
                        in_set[p, 0] += w
                        in_set[p, 1] += w * (c == p)
    return labelled, referenced, right, per_class, in_set


@pytest.mark.parametrize("pixel_like", [False, True])
def test_reference_figures_equal_a_per_superpixel_count(pixel_like):
    problems = [random_problem(60, seed=s, reference_share=0.6, reference_correct=0.7) for s in range(3)]
    rng = np.random.default_rng(5)
    # superpixel sizes on the majority class, or mixed per-class areas as label images give them
    truth = [rng.integers(0, 4, (p.m, N_CLASSES)).astype(float) if pixel_like else class_weights(p) for p in problems]
    labelled, referenced, right, per_class, in_set = brute_force(problems, truth)
    quality = reference_quality(problems, truth)
    assert quality["area_share"] == pytest.approx(referenced / labelled)
    assert quality["accuracy"] == pytest.approx(right / referenced)
    for c, name in enumerate(CLASS_NAMES):
        figures, differ = quality["classes"][name], quality["differ"]["classes"][name]
        if per_class[c, 0]:
            assert figures["share"] == pytest.approx(per_class[c, 0] / referenced)
            assert figures["accuracy"] == pytest.approx(per_class[c, 1] / per_class[c, 0])
        else:
            assert np.isnan(figures["accuracy"])
        if in_set[c, 0]:
            assert differ["share"] == pytest.approx(in_set[c, 0] / labelled)
            assert differ["error"] == pytest.approx(in_set[c, 1] / in_set[c, 0])
        else:
            assert np.isnan(differ["error"])
    assert quality["differ"]["error"] == pytest.approx(in_set[:, 1].sum() / in_set[:, 0].sum())
    assert np.isnan(quality["classes"]["unknown"]["accuracy"])  # unknown never gets a reference


def test_headroom_share_is_nan_without_headroom():
    assert headroom_share(0.5, 0.7, 0.55) == pytest.approx(0.25)
    assert headroom_share(0.5, 0.7, 0.45) == pytest.approx(-0.25)  # the loss points the wrong way
    assert np.isnan(headroom_share(0.5, 0.5, 0.5)) and np.isnan(headroom_share(0.5, 0.501, 0.6))
    assert np.isnan(headroom_share(0.5, 0.7, float("nan")))


def test_the_sampled_thetas_lie_on_the_line_and_around_it():
    oracle = np.linspace(0.5, 2.0, N_THETA)
    thetas = sample_thetas(initial_theta(), oracle, 3, 0.5, np.random.default_rng(0))
    assert len(thetas) == LINE_POINTS * 4
    np.testing.assert_array_equal(thetas[0], initial_theta())
    np.testing.assert_allclose(thetas[-4], oracle)
    ratios = np.log(thetas[-3] / thetas[-4])
    assert 0.2 < ratios.std() < 1.0  # log-normal, spread 0.5
    assert len(sample_thetas(initial_theta(), oracle, 0, 0.5, np.random.default_rng(0))) == LINE_POINTS


def test_rank_agreement_is_spearman_of_minus_loss_and_accuracy():
    rng = np.random.default_rng(1)
    losses, accuracies = rng.random(12), rng.random(12)
    assert rank_agreement(losses, accuracies) == pytest.approx(spearmanr(-losses, accuracies).statistic)
    assert rank_agreement([3, 2, 1], [0.1, 0.2, 0.3]) == pytest.approx(1.0)
    assert rank_agreement([1, 2, 3], [0.1, 0.2, 0.3]) == pytest.approx(-1.0)
    assert np.isnan(rank_agreement([1, 2, 3], [0.5, 0.5, 0.5])) and np.isnan(rank_agreement([1, 2], [0.1, 0.2]))


def test_a_segment_signal_ranks_the_budgets_thetas_on_the_fitted_frames():
    problems = [random_problem(120, seed=s, bias=[0, 0, 0, 2.0, 0, 0, 0]) for s in range(4)]
    budget = OracleBudget(fit_frames=3, batch=2, steps=30, restarts=1)
    oracle = fit_oracle(problems, budget=budget)
    local = loss_oracle(problems, LossWeights(), budget=budget)
    signal = segment_signal(problems, oracle, local, LossWeights(), budget=budget, seed=(0, 0, 1))
    assert signal["ranking"]["thetas"] == LINE_POINTS * 2 and signal["ranking"]["frames"] == 3
    assert -1 <= signal["ranking"]["spearman"] <= 1
    assert signal["headroom_share"] == pytest.approx(headroom_share(oracle.frozen.accuracy, oracle.accuracy, local.accuracy))
    expected = reference_quality(problems, [class_weights(p) for p in problems])
    assert json.dumps(signal["references"]) == json.dumps(expected)  # NaN where a class has no area


def test_docstring_example():
    result = doctest.testmod(signal_quality)
    assert result.failed == 0 and result.attempted > 0
