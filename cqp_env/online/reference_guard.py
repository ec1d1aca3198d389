"""The reference guard: an agree set S_p is dropped while its agreement with the laser's geometry collapses,
and restored when it recovers (docs/oracle.md "Laser references").

Per class p its drift statistic is the contradicted share of S_p's witnessed area over the last `window`
frames of the stream: the area of S_p's superpixels on which the laser's geometry shows another class
(`perception.references.laser_classes`), over the area of those on which it shows any class (ground under a
vegetation reference shows neither: grass lies on the ground plane). S_p is dropped
while that share exceeds `drop` and restored once it falls below `restore` (< drop, so that it does not
flicker); a class witnessed on less than `min_witnessed` superpixels over the window keeps its state. For
ground, vegetation and building the laser is the only independent witness (the FCN reports pedestrians and
vehicles only); the guard watches every class.
"""
from __future__ import annotations

from collections import deque

import numpy as np

from cqp_env.core.classes import CLASS_NAMES, GROUND, N_CLASSES, VEGETATION
from cqp_env.perception.references import laser_classes

# chosen on training worlds (docs/results/2026-12-25-laser-references.md)
WINDOW, DROP, RESTORE, MIN_WITNESSED = 5, 0.5, 0.3, 20


class ReferenceGuard:
    """Drops and restores agree sets of the frames the env serves, from the frames of the stream seen so far."""

    def __init__(self, window: int = WINDOW, drop: float = DROP, restore: float = RESTORE,
                 min_witnessed: int = MIN_WITNESSED):
        if not (isinstance(window, int) and window >= 1):
            raise ValueError(f"ReferenceGuard: window must be an integer ≥ 1, got {window!r}")
        if not 0 <= restore <= drop <= 1:
            raise ValueError(f"ReferenceGuard: need 0 ≤ restore ≤ drop ≤ 1, got restore={restore!r}, drop={drop!r}")
        self.window, self.drop, self.restore, self.min_witnessed = window, drop, restore, min_witnessed
        self.recent = deque(maxlen=window)  # per frame: (contradicted area, witnessed area, witnessed count) per class
        self.dropped = np.zeros(N_CLASSES, dtype=bool)

    def observe(self, agree: np.ndarray, shown: np.ndarray, size: np.ndarray) -> np.ndarray:
        """Take in a new frame (its agree labels, the classes its laser shows (−1 none), superpixel sizes) and
        return the classes dropped from now on (bool per class)."""
        agree, shown, size = np.asarray(agree), np.asarray(shown), np.asarray(size, dtype=np.float64)
        witnessed = (agree >= 0) & (shown >= 0) & ~((agree == VEGETATION) & (shown == GROUND))
        contradicted = witnessed & (shown != agree)
        self.recent.append(np.stack([
            np.bincount(agree[contradicted], weights=size[contradicted], minlength=N_CLASSES),
            np.bincount(agree[witnessed], weights=size[witnessed], minlength=N_CLASSES),
            np.bincount(agree[witnessed], minlength=N_CLASSES)]))
        share = self.drift()
        decided = np.sum(self.recent, axis=0)[2] >= self.min_witnessed
        self.dropped = np.where(decided & (share > self.drop), True,
                                np.where(decided & (share < self.restore), False, self.dropped))
        return self.dropped.copy()

    def drift(self) -> np.ndarray:
        """The drift statistic per class over the window (NaN where nothing is witnessed)."""
        contradicted_area, witnessed_area, _ = np.sum(self.recent, axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            return contradicted_area / witnessed_area

    def observe_problem(self, problem) -> np.ndarray:
        """`observe` of a FrameProblem (its agree labels and laser geometry)."""
        if problem.laser_stats is None:
            raise ValueError("the reference guard needs laser statistics, and this problem has none (random problems, "
                             "scanless frames, or prepared before pipeline version 3: prepare it again)")
        return self.observe(problem.agree, laser_classes(problem.laser_stats, problem.on_ground), problem.size)

    def apply(self, agree: np.ndarray) -> np.ndarray:
        """The agree labels without the dropped sets (−1 there)."""
        return np.where(self.dropped[np.maximum(agree, 0)] & (agree >= 0), -1, agree)

    def dropped_names(self) -> list[str]:
        """The names of the classes dropped now."""
        return [CLASS_NAMES[c] for c in np.flatnonzero(self.dropped)]
