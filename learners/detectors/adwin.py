"""ADWIN, the adaptive-window change detector."""
from __future__ import annotations

import math

import numpy as np

from learners.detectors.base import DriftDetector
from learners.hyperparameters import Interval


class ADWIN(DriftDetector):
    """ADWIN (Bifet & Gavaldà 2007): an adaptive window, cut when two sub-windows' means differ by more than

    ε_cut = √(2/m · σ²_W · ln(2/δ')) + 2/(3m) · ln(2/δ'),  1/m = 1/(n0 − c) + 1/(n1 − c),  δ' = δ / ln|W|,

    (c = ``min_window_length`` − 1, as River), checked every ``clock`` values over the bucket borders of the
    exponential histogram (at most ``max_buckets`` buckets per size). On a cut the oldest buckets are
    dropped until no cut remains, so the window keeps the data after the change (the paper's rule).

    Parameters
    ----------
    delta : float, default 0.002
        confidence δ of the cut test.
    clock : int, default 32
        values between two cut checks.
    max_buckets : int, default 5
        buckets per size in the exponential histogram.
    min_window_length : int, default 5
        least sub-window length c + 1.
    grace_period : int, default 10
        values seen before the first cut check.

    Examples
    --------
    >>> from learners.detectors import ADWIN
    >>> adwin = ADWIN(delta=0.01)
    >>> [i for i, x in enumerate([0.0, 1.0] * 100 + [5.0, 6.0] * 25) if adwin.update(x).drift_detected]
    [223]
    """

    name = "adwin"
    constraints = {
        "delta": Interval(0.0, 1.0, "neither"),
        "clock": Interval(1, None, "left", integer=True),
        "max_buckets": Interval(2, None, "left", integer=True),
        "min_window_length": Interval(1, None, "left", integer=True),
        "grace_period": Interval(1, None, "left", integer=True),
    }

    def __init__(self, delta=0.002, clock=32, max_buckets=5, min_window_length=5, grace_period=10):
        super().__init__(delta=delta, clock=clock, max_buckets=max_buckets, min_window_length=min_window_length,
                         grace_period=grace_period)

    def init_state(self):
        # buckets oldest first: sizes (counts), totals, variances (sums of squared deviations)
        return {"sizes": [], "totals": [], "variances": [], "width": 0, "total": 0.0, "variance": 0.0,
                "tick": 0, "detections": 0}

    @property
    def width(self) -> int:
        return self.state["width"]

    @property
    def estimation(self) -> float:
        """Mean of the current window."""
        return self.state["total"] / self.state["width"] if self.state["width"] else 0.0

    def update_state(self, x):
        self._insert(x)
        state = self.state
        state["tick"] += 1
        if state["tick"] % self.hyper["clock"] or state["width"] <= self.hyper["grace_period"]:
            return False
        detected = False
        while state["width"] > 1 and self._has_cut():
            detected = True
            self._drop_oldest()
        state["detections"] += detected
        return detected

    def _insert(self, x):
        state = self.state
        width, total = state["width"], state["total"]
        if width:
            state["variance"] += width * (x - total / width) ** 2 / (width + 1)
        state["width"], state["total"] = width + 1, total + x
        state["sizes"].append(1)
        state["totals"].append(x)
        state["variances"].append(0.0)
        self._compress()

    def _compress(self):
        """Merge the two oldest buckets of a size when there are more than ``max_buckets`` of it."""
        sizes, totals, variances = self.state["sizes"], self.state["totals"], self.state["variances"]
        size = 1
        while True:
            same = [i for i, s in enumerate(sizes) if s == size]
            if len(same) <= self.hyper["max_buckets"]:
                return
            i, j = same[0], same[1]
            mean_i, mean_j = totals[i] / size, totals[j] / size
            merged_var = variances[i] + variances[j] + size * size * (mean_i - mean_j) ** 2 / (2 * size)
            sizes[i], totals[i], variances[i] = 2 * size, totals[i] + totals[j], merged_var
            del sizes[j], totals[j], variances[j]
            size *= 2

    def _has_cut(self) -> bool:
        state, hyper = self.state, self.hyper
        width, c = state["width"], hyper["min_window_length"] - 1
        n0 = np.cumsum(state["sizes"][:-1], dtype=np.float64)
        u0 = np.cumsum(state["totals"][:-1])
        n1, u1 = width - n0, state["total"] - u0
        ok = (n0 >= hyper["min_window_length"]) & (n1 >= hyper["min_window_length"])
        if not ok.any():
            return False
        n0, n1, u0, u1 = n0[ok], n1[ok], u0[ok], u1[ok]
        log_term = math.log(2 * math.log(width) / hyper["delta"])
        m_recip = 1 / (n0 - c) + 1 / (n1 - c)
        epsilon = np.sqrt(2 * m_recip * (state["variance"] / width) * log_term) + 2 / 3 * log_term * m_recip
        return bool(np.any(np.abs(u0 / n0 - u1 / n1) > epsilon))

    def _drop_oldest(self):
        state = self.state
        n, u, v = state["sizes"].pop(0), state["totals"].pop(0), state["variances"].pop(0)
        state["width"] -= n
        state["total"] -= u
        mean_rest = state["total"] / state["width"]
        state["variance"] = max(0.0, state["variance"] - v - n * state["width"] * (u / n - mean_rest) ** 2
                                / (n + state["width"]))
