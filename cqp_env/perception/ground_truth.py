"""A frame's ground truth per superpixel (FrameProblem.gt) and what it was taken from: the majority class of its
labelled pixels when the frame has a label image, else of its labelled laser points (SemanticKITTI scans
without dense labels), else none. Metrics then say which (cqp_env.metrics.scoring_unit)."""
from __future__ import annotations

import numpy as np

from cqp_env.classes import N_CLASSES, UNLABELLED
from cqp_env.perception.projection import project_to_image
from cqp_env.perception.superpixels import superpixel_majority

PIXELS, LASER_POINTS, NONE = "pixels", "laser_points", "none"  # FrameProblem.meta["ground_truth"]


def laser_point_majority(frame, superpixels: np.ndarray, m: int, min_depth: float = 0.5) -> np.ndarray:
    """Majority class of the labelled laser points landing on each superpixel (−1 where none lands)."""
    projection = project_to_image(frame.calib, frame.points, superpixels.shape, min_depth)
    labels = np.asarray(frame.point_labels)[projection.index].astype(np.int64)
    counted = labels != UNLABELLED
    if (labels[counted] >= N_CLASSES).any():
        raise ValueError(f"frame {frame.drive}#{frame.index}: point labels must lie in 0..{N_CLASSES - 1} or be "
                         f"{UNLABELLED}, found {np.unique(labels[counted & (labels >= N_CLASSES)])[:5].tolist()}")
    owner = superpixels[projection.row[counted], projection.col[counted]].astype(np.int64)
    counts = np.bincount(owner * N_CLASSES + labels[counted], minlength=m * N_CLASSES).reshape(m, N_CLASSES)
    majority = counts.argmax(1)
    majority[counts.max(1) == 0] = -1
    return majority


def superpixel_ground_truth(frame, superpixels: np.ndarray, m: int, min_depth: float = 0.5):
    """(gt m int, source): pixel-label majority, else laser-point majority, else all −1; source names which."""
    if frame.labels is not None:
        return superpixel_majority(frame.labels, superpixels, m, N_CLASSES, ignore=UNLABELLED)[0], PIXELS
    if frame.point_labels is not None and frame.has_scan:
        return laser_point_majority(frame, superpixels, m, min_depth), LASER_POINTS
    return np.full(m, -1, dtype=np.int64), NONE
