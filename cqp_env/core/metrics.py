"""Segmentation metrics of docs/design.md "Metrics": per-class precision, recall, binary accuracy and F1, their macro
average over the six classes other than `unknown`, and overall accuracy — from one weighted confusion matrix.

Pixels are scored through the superpixel map when a pixel ground-truth image exists, otherwise superpixels
are scored weighted by their size in pixels. Undefined ratios (a class absent from both prediction and
ground truth) are NaN and left out of the macro average.
"""
from __future__ import annotations

import numpy as np

from cqp_env.core.classes import CLASS_NAMES, N_CLASSES, UNKNOWN, UNLABELLED
# scipy.stats is imported inside `student_interval`: it is slow to load and most users of the metrics never need it

MACRO_CLASSES = tuple(c for c in range(N_CLASSES) if c != UNKNOWN)
PER_CLASS = ("precision", "recall", "accuracy", "f1")
# names a scenario may ask the report for; "recovery" is the post-switch mean accuracy (see runs/report.py)
SUMMARY_METRICS = ("accuracy", "macro_precision", "macro_recall", "macro_accuracy", "macro_f1",
                   "accuracy_referenced", "accuracy_unreferenced", "recovery")


def confusion_matrix(truth, predicted, weights=None) -> np.ndarray:
    """7×7 matrix C[t, p] = total weight of items with true class t predicted as p (np.bincount)."""
    truth = np.asarray(truth, dtype=np.int64).ravel()
    predicted = np.asarray(predicted, dtype=np.int64).ravel()
    if truth.shape != predicted.shape:
        raise ValueError(f"truth and predicted differ in size: {truth.size} vs {predicted.size}")
    if truth.size and (truth.min() < 0 or truth.max() >= N_CLASSES or predicted.min() < 0 or predicted.max() >= N_CLASSES):
        raise ValueError(f"class ids must lie in 0..{N_CLASSES - 1}")
    weights = None if weights is None else np.asarray(weights, dtype=np.float64).ravel()
    flat = np.bincount(truth * N_CLASSES + predicted, weights=weights, minlength=N_CLASSES * N_CLASSES)
    return flat.reshape(N_CLASSES, N_CLASSES).astype(np.float64)


def scores(confusion) -> dict:
    """Per-class and macro metrics of a confusion matrix, as a flat dict of floats."""
    c = np.asarray(confusion, dtype=np.float64)
    total = c.sum()
    tp = np.diag(c)
    predicted, actual = c.sum(0), c.sum(1)
    with np.errstate(invalid="ignore", divide="ignore"):
        precision = tp / predicted
        recall = tp / actual
        f1 = 2 * tp / (predicted + actual)
        binary_accuracy = (total - predicted - actual + 2 * tp) / total
        overall = tp.sum() / total
    result = {"accuracy": float(overall)}
    per_class = {"precision": precision, "recall": recall, "accuracy": binary_accuracy, "f1": f1}
    macro = list(MACRO_CLASSES)
    for name, values in per_class.items():
        chosen = values[macro]
        result[f"macro_{name}"] = float(np.nanmean(chosen)) if np.any(np.isfinite(chosen)) else float("nan")
        for k, class_name in enumerate(CLASS_NAMES):
            result[f"{name}[{class_name}]"] = float(values[k])
    result["macro_f1_thesis"] = f1_thesis(result["macro_precision"], result["macro_recall"])
    return result


def f1_thesis(macro_precision: float, macro_recall: float) -> float:
    """Table 3.2's "F1 Score": 2·P̄·R̄/(P̄ + R̄) of the macro precision and recall (docs/design.md "The two F1s";
    every printed row equals it, not the mean of per-class F1s); NaN when either is undefined or both are 0."""
    p, r = float(macro_precision), float(macro_recall)
    return 2 * p * r / (p + r) if np.isfinite(p) and np.isfinite(r) and p + r > 0 else float("nan")


def frame_confusion(problem, labels, pixel_labels=None):
    """The weighted confusion matrix of one frame's superpixel labelling (pixels when `pixel_labels`, H×W with
    255 = none, is given; else superpixels by size), or None when the frame has no ground truth; frames pool
    by summing these."""
    labels = np.asarray(labels, dtype=np.int64)
    if labels.shape != (problem.m,):
        raise ValueError(f"labels must have shape ({problem.m},), got {labels.shape}")
    if pixel_labels is not None:
        if problem.superpixels is None:
            raise ValueError("pixel_labels given but the problem has no superpixel map")
        pixel_labels = np.asarray(pixel_labels)
        if pixel_labels.shape != problem.superpixels.shape:
            raise ValueError(f"pixel_labels shape {pixel_labels.shape} differs from the superpixel map {problem.superpixels.shape}")
        known = pixel_labels != UNLABELLED
        return confusion_matrix(pixel_labels[known], labels[problem.superpixels[known]]) if known.any() else None
    known = problem.gt >= 0
    return confusion_matrix(problem.gt[known], labels[known], problem.size[known]) if known.any() else None


def scoring_unit(problem, pixel_labels=None) -> str:
    """What `frame_metrics` scores a frame on: "pixels" (a label image), "superpixels" (their majority class of
    labelled pixels, by size), "superpixels of laser points" (their majority class of labelled laser points, by
    size: SemanticKITTI frames without pixel labels) or "none" (no ground truth)."""
    if pixel_labels is not None:
        return "pixels"
    source = problem.meta.get("ground_truth", "pixels" if (problem.gt >= 0).any() else "none")
    return {"pixels": "superpixels", "laser_points": "superpixels of laser points"}.get(source, "none")


def frame_metrics(problem, labels, pixel_labels=None) -> dict:
    """Scores of a superpixel labelling of one frame; pixels when `pixel_labels` (H×W, 255 = none) is given.

    Also reports size-weighted accuracy on superpixels with and without a reference label (Figure 4.2).
    Returns an empty dict when the frame has no ground truth at all.
    """
    labels = np.asarray(labels, dtype=np.int64)
    confusion = frame_confusion(problem, labels, pixel_labels)
    if confusion is None:
        return {}
    result = scores(confusion)
    referenced = problem.agree >= 0
    for name, subset in (("accuracy_referenced", referenced), ("accuracy_unreferenced", ~referenced)):
        chosen = subset & (problem.gt >= 0)
        weight = problem.size[chosen].sum()
        correct = problem.size[chosen & (labels == problem.gt)].sum()
        result[name] = float(correct / weight) if weight > 0 else float("nan")
    return result


MIN_INTERVAL_VALUES = 3  # below this many values a t interval says little: the values themselves are shown
INTERVAL_NAME = "mean ± 95 % CI (t)"


def student_interval(values) -> tuple[float, float]:
    """Mean and half-width of Student's t 95 % interval of the mean (0 for one value): t with n − 1 degrees of
    freedom, 2.78 at five worlds rather than the normal 1.96 (docs/design.md "Intervals")."""
    from scipy.stats import t

    values = np.asarray(values, dtype=np.float64)
    n = len(values)
    half = t.ppf(0.975, n - 1) * values.std(ddof=1) / np.sqrt(n) if n > 1 else 0.0
    return float(values.mean()), float(half)


def _finite(values) -> np.ndarray:
    values = np.asarray(values, dtype=np.float64).ravel()
    return values[np.isfinite(values)]


def interval_label(n: int) -> str:
    """What a cell of `format_interval` over n values holds: 'mean ± 95 % CI (t), n = 5', or 'values, n = 2'
    below three values — for every table header, legend and printed line."""
    return f"{INTERVAL_NAME}, n = {n}" if n >= MIN_INTERVAL_VALUES else f"values, n = {n}"


LARGE = 1e6  # from this magnitude on a figure is printed in scientific notation (a diverging loss has 90 digits)


def format_number(value: float, digits: int = 3, signed: bool = False) -> str:
    """One figure with `digits` decimals, or 3 significant digits in scientific notation from |x| ≥ 1e6 on
    ('1.23e+90'), so that a diverging learner's figure keeps to its column."""
    sign = "+" if signed else ""
    return f"{value:{sign}.2e}" if abs(value) >= LARGE else f"{value:{sign}.{digits}f}"


def format_interval(values, digits: int = 3, signed: bool = False) -> str:
    """The one way a figure over seeds, worlds or frames is printed (docs/design.md "Intervals"): the finite
    values' mean ± the 95 % Student-t half-width, or below three values the values themselves ('0.700, 0.712');
    '—' when none is finite. `signed` prints differences with their sign; see `format_number` for large ones."""
    values = _finite(values)
    if not len(values):
        return "—"
    if len(values) < MIN_INTERVAL_VALUES:
        return ", ".join(format_number(v, digits, signed) for v in values)
    mean, half = student_interval(values)
    return f"{format_number(mean, digits, signed)} ± {format_number(half, digits)}"


def labelled_interval(values, digits: int = 3, signed: bool = False) -> str:
    """`format_interval` with its label: '0.733 ± 0.089 (mean ± 95 % CI (t), n = 5)'."""
    return f"{format_interval(values, digits, signed)} ({interval_label(len(_finite(values)))})"


def format_sd(values, digits: int = 3) -> str:
    """A standard deviation where one is asked for, labelled: '0.733 (sd 0.007, n = 5)'."""
    values = _finite(values)
    if not len(values):
        return "—"
    sd = values.std(ddof=1) if len(values) > 1 else float("nan")
    return f"{values.mean():.{digits}f} (sd {sd:.{digits}f}, n = {len(values)})"


def class_weights(problem, pixel_labels=None) -> np.ndarray:
    """m×7 ground-truth weight of each superpixel per class: its labelled pixels per class when a label image
    (H×W, 255 = none) is given, else its size on its majority class (none where gt = −1). Scoring from these
    is frame_metrics's confusion matrix, without keeping the image-sized maps."""
    if pixel_labels is None:
        weights = np.zeros((problem.m, N_CLASSES))
        known = np.flatnonzero(problem.gt >= 0)
        weights[known, problem.gt[known]] = problem.size[known]
        return weights
    pixel_labels = np.asarray(pixel_labels)
    if problem.superpixels is None or pixel_labels.shape != problem.superpixels.shape:
        raise ValueError("pixel_labels need the problem's superpixel map, of the same shape")
    known = pixel_labels != UNLABELLED
    codes = problem.superpixels[known].astype(np.int64) * N_CLASSES + pixel_labels[known]
    return np.bincount(codes, minlength=problem.m * N_CLASSES).reshape(problem.m, N_CLASSES).astype(np.float64)
