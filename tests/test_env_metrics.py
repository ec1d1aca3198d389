"""Segmentation metrics checked against scikit-learn and between the pixel and superpixel paths."""
import numpy as np
import pytest
from sklearn.metrics import accuracy_score, precision_recall_fscore_support

from cqp_env.core.classes import CLASS_NAMES, UNLABELLED
from cqp_env.core.metrics import MACRO_CLASSES, confusion_matrix, f1_thesis, frame_metrics, scores
from cqp_env.core.problem import FrameProblem
from cqp_env.reproduce.chapter3.thesis import TABLE_3_2


def _problem(m, gt, size, agree=None, superpixels=None):
    unary = np.full((m, 7), 1 / 7)
    return FrameProblem(unary=unary, edges=np.zeros((0, 2), int), dissim=np.zeros(0), group=-np.ones(m, int),
                        laser_hit=np.zeros(m, bool), on_ground=np.zeros(m, bool), fcn=-np.ones(m, int), plda=unary,
                        agree=-np.ones(m, int) if agree is None else agree, differ=np.zeros((m, 7), bool), gt=gt,
                        size=size, superpixels=superpixels)


def test_scores_match_sklearn_with_weights():
    rng = np.random.default_rng(0)
    truth = rng.integers(0, 7, 500)
    predicted = np.where(rng.random(500) < 0.6, truth, rng.integers(0, 7, 500))
    weights = rng.integers(1, 50, 500).astype(float)
    result = scores(confusion_matrix(truth, predicted, weights))
    p, r, f, _ = precision_recall_fscore_support(truth, predicted, labels=range(7), sample_weight=weights,
                                                 zero_division=np.nan)
    assert result["accuracy"] == pytest.approx(accuracy_score(truth, predicted, sample_weight=weights))
    for k, name in enumerate(CLASS_NAMES):
        assert result[f"precision[{name}]"] == pytest.approx(p[k])
        assert result[f"recall[{name}]"] == pytest.approx(r[k])
        assert result[f"f1[{name}]"] == pytest.approx(f[k])
        binary = accuracy_score(truth == k, predicted == k, sample_weight=weights)
        assert result[f"accuracy[{name}]"] == pytest.approx(binary)
    macro = list(MACRO_CLASSES)
    assert result["macro_f1"] == pytest.approx(np.mean(f[macro]))
    assert result["macro_precision"] == pytest.approx(np.mean(p[macro]))


def test_f1_thesis_by_hand_and_on_table_3_2():
    # ground (1) 3 right 1 as building; building (3) 1 right 1 as ground; sky (4) 2 right
    truth = np.array([1, 1, 1, 1, 3, 3, 4, 4])
    predicted = np.array([1, 1, 1, 3, 3, 1, 4, 4])
    result = scores(confusion_matrix(truth, predicted))
    p = (3 / 4 + 1 / 2 + 1) / 3  # precision of ground, building, sky (others absent: left out)
    r = (3 / 4 + 1 / 2 + 1) / 3
    assert result["macro_f1_thesis"] == pytest.approx(2 * p * r / (p + r))
    truth, predicted = np.array([1, 1, 1, 3]), np.array([1, 3, 3, 3])  # P̄ = (1 + 1/3)/2, R̄ = (1/3 + 1)/2
    result = scores(confusion_matrix(truth, predicted))
    assert result["macro_f1_thesis"] == pytest.approx(2 / 3) and result["macro_f1"] == pytest.approx(0.5)
    for method, row in TABLE_3_2.items():  # every printed row, to the rounding of its printed P̄ and R̄ (4 places)
        assert f1_thesis(row["precision"][0], row["recall"][0]) == pytest.approx(row["f1_thesis"][0], abs=5e-4), method
    assert np.isnan(f1_thesis(float("nan"), 0.5)) and np.isnan(f1_thesis(0.0, 0.0))


def test_absent_class_is_nan_and_left_out_of_macro():
    truth = np.array([1, 1, 2, 2])
    predicted = np.array([1, 2, 2, 2])
    result = scores(confusion_matrix(truth, predicted))
    assert np.isnan(result["precision[sky]"]) and np.isnan(result["recall[sky]"])
    assert result["macro_recall"] == pytest.approx((0.5 + 1.0) / 2)


def test_pixel_path_equals_size_weighted_superpixels_when_superpixels_are_pure():
    rng = np.random.default_rng(1)
    m, height, width = 40, 20, 30
    superpixels = np.sort(rng.integers(0, m, height * width))
    superpixels[:m] = np.arange(m)
    superpixels = np.sort(superpixels).reshape(height, width).astype(np.int32)
    size = np.bincount(superpixels.ravel(), minlength=m)
    gt = rng.integers(0, 7, m)
    labels = np.where(rng.random(m) < 0.7, gt, rng.integers(0, 7, m))
    problem = _problem(m, gt, size, agree=np.where(rng.random(m) < 0.3, gt, -1), superpixels=superpixels)
    by_pixels = frame_metrics(problem, labels, pixel_labels=gt[superpixels].astype(np.uint8))
    by_superpixels = frame_metrics(problem, labels)
    for key, value in by_superpixels.items():
        assert by_pixels[key] == pytest.approx(value, nan_ok=True), key


def test_unlabelled_pixels_are_ignored_and_no_truth_gives_empty():
    m = 2
    superpixels = np.array([[0, 0, 1, 1]], dtype=np.int32)
    problem = _problem(m, np.array([1, 2]), np.array([2, 2]), superpixels=superpixels)
    pixels = np.array([[1, UNLABELLED, 2, 1]], dtype=np.uint8)
    result = frame_metrics(problem, np.array([1, 2]), pixel_labels=pixels)
    assert result["accuracy"] == pytest.approx(2 / 3)
    assert frame_metrics(_problem(m, np.array([-1, -1]), np.array([1, 1])), np.array([0, 0])) == {}
    with pytest.raises(ValueError, match="labels must have shape"):
        frame_metrics(problem, np.array([1]))
