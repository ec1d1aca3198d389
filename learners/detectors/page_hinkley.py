"""The Page-Hinkley test of a change in a stream's mean."""
from __future__ import annotations

from learners.detectors.base import DriftDetector
from learners.hyperparameters import CHECKED_BY_OWNER, Interval, parse_choice


class PageHinkley(DriftDetector):
    """Page-Hinkley test (Page 1954) for a rise (``mode="up"``), a fall (``"down"``) or both of the mean.

    The cumulative deviation m_t = max(0, α·m_{t−1} + (x_t − x̄_t − δ)) is compared with ``threshold``
    once ``min_instances`` values were seen; after a detection the test starts afresh. Defaults and
    update order follow River's ``drift.PageHinkley`` (mode "up").

    Parameters
    ----------
    min_instances : int, default 30
        values seen before the test can fire.
    delta : float, default 0.005
        tolerated deviation δ subtracted from every step.
    threshold : float, default 50.0
        the cumulative deviation that signals a change.
    alpha : float, default 0.9999
        forgetting factor α of the cumulative deviation.
    mode : str, default 'up'
        ``"up"`` (a rise of the mean), ``"down"`` or ``"both"``.

    Examples
    --------
    >>> from learners.detectors import PageHinkley
    >>> ph = PageHinkley(threshold=5.0, min_instances=5)
    >>> [i for i, x in enumerate([0.0] * 20 + [2.0] * 10) if ph.update(x).drift_detected]
    [22]
    """

    name = "page-hinkley"
    constraints = {
        "min_instances": Interval(1, None, "left", integer=True),
        "delta": Interval(0.0, None, "left"),
        "threshold": Interval(0.0, None, "neither"),
        "alpha": Interval(0.0, 1.0, "right"),
        "mode": CHECKED_BY_OWNER,
    }

    def __init__(self, min_instances=30, delta=0.005, threshold=50.0, alpha=1 - 0.0001, mode="up"):
        parse_choice(self, "mode", mode, ("up", "down", "both"))
        super().__init__(min_instances=min_instances, delta=delta, threshold=threshold, alpha=alpha, mode=mode)

    def init_state(self):
        return {"count": 1, "mean": 0.0, "sum_up": 0.0, "sum_down": 0.0}

    def update_state(self, x):
        state, hyper = self.state, self.hyper
        if state["drift_detected"]:
            self.reset()
            state = self.state
        state["mean"] += (x - state["mean"]) / state["count"]
        state["sum_up"] = max(0.0, hyper["alpha"] * state["sum_up"] + (x - state["mean"] - hyper["delta"]))
        state["sum_down"] = max(0.0, hyper["alpha"] * state["sum_down"] + (state["mean"] - x - hyper["delta"]))
        state["count"] += 1
        if state["count"] < hyper["min_instances"]:
            return False
        up = hyper["mode"] in ("up", "both") and state["sum_up"] >= hyper["threshold"]
        down = hyper["mode"] in ("down", "both") and state["sum_down"] >= hyper["threshold"]
        return bool(up or down)
