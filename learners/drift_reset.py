"""ADAGRAD whose accumulator G resets when a change detector on the loss stream fires."""
import numpy as np

from learners.registry import register
from learners.adagrad import Adagrad
from learners.hyperparameters import CHECKED_BY_OWNER
from learners.detectors import make_detector


@register("drift-reset")
class DriftReset(Adagrad):
    """ADAGRAD + a change detector (`learners.detectors`) fed one scalar of every step's observation;
    when it fires, G is reset so that the rate is high again while Θ follows the new distribution.

    ``signal`` is the observation key watched (default the loss; e.g. ``unary_confidence``, which a
    classifier drift moves whatever the learner does); the detector sees it divided by its first value,
    so thresholds are scale-free. ``detector`` is a detector spec; the default Page-Hinkley test looks for
    a rise only (a falling loss is learning progress). ``state["resets"]`` / ``state["reset_steps"]``
    record the resets.

    Parameters
    ----------
    lr, lr_decay, weight_decay, initial_accumulator_value, eps : as `Adagrad`'s (same defaults)
    detector : str, default 'page-hinkley:threshold=3,delta=0.05,min_instances=10'
        detector spec (`learners.detectors.make_detector`), e.g. ``"adwin:delta=0.01"``.
    signal : str, default 'loss'
        observation key whose value the detector watches (divided by its first value).

    Examples
    --------
    >>> import learners
    >>> opt = learners.make("drift-reset", detector="page-hinkley:threshold=1,min_instances=5")
    >>> opt.reset([1.0])
    >>> for loss in [1.0] * 20 + [2.0] * 5:
    ...     _ = opt.step({"theta": [1.0], "grad": [0.1], "loss": loss})
    >>> opt.state["reset_steps"]
    [22]
    """

    constraints = {**Adagrad.constraints, "detector": CHECKED_BY_OWNER, "signal": CHECKED_BY_OWNER}

    def __init__(self, lr=0.037, lr_decay=0.0, weight_decay=0.0, initial_accumulator_value=0.0, eps=1e-10,
                 detector="page-hinkley:threshold=3,delta=0.05,min_instances=10", signal="loss"):
        make_detector(detector)  # validates the spec now, naming the bad value
        if not isinstance(signal, str) or not signal:
            raise ValueError(f"DriftReset: hyperparameter 'signal' must be an observation key, got {signal!r}")
        super().__init__(lr=lr, lr_decay=lr_decay, weight_decay=weight_decay,
                         initial_accumulator_value=initial_accumulator_value, eps=eps, detector=detector,
                         signal=signal)

    def init_state(self, theta0):
        self.detector = make_detector(self.hyper["detector"])
        return {**super().init_state(theta0), "detector": self.detector.state, "scale": None,
                "resets": 0, "reset_steps": []}

    def update(self, obs, grad):
        delta = self.adagrad_update(obs, grad)
        key = self.hyper["signal"]
        if key not in obs:
            raise KeyError(f"{self.name}.step: observation has no {key!r} to watch (keys: {sorted(obs)})")
        value = float(np.asarray(obs[key], dtype=np.float64).reshape(-1)[0])
        if self.state["scale"] is None:
            self.state["scale"] = abs(value) or 1.0
        if self.detector.update(value / self.state["scale"]).drift_detected:
            self.reset_accumulator()
            self.state["resets"] += 1
            self.state["reset_steps"].append(self.state["steps"] + 1)
        self.state["detector"] = self.detector.state
        return delta

    def load_state_dict(self, state_dict):
        super().load_state_dict(state_dict)
        self.detector = make_detector(self.hyper["detector"])
        self.detector.state = self.state["detector"]
