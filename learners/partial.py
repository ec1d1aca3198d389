"""The thesis's "partial online CQP": any learner, frozen from the first scenario switch on."""
import numpy as np

from learners.registry import make, register
from learners.protocol import CHECKED_BY_OWNER, Learner


def after_switch(obs) -> bool:
    """Whether the observation says the stream has passed a switch (``after_switch``, else ``switch``)."""
    return bool(np.any(obs.get("after_switch", obs.get("switch", False))))


@register("partial")
class Partial(Learner):
    """Runs ``inner`` (a registered learner name; extra hyperparameters go to it) until the first step
    whose observation reports a switch, then returns ΔΘ = 0 for the rest of the run.

    Parameters
    ----------
    inner : str, default 'adagrad'
        name of the registered learner that runs until the first switch.
    **inner_hyper
        hyperparameters of ``inner``.

    Examples
    --------
    >>> import learners
    >>> opt = learners.make("partial", inner="sgd", lr=0.5)
    >>> opt.reset([1.0])
    >>> [float(opt.step({"theta": [1.0], "grad": [1.0], "loss": 0.0, "after_switch": s})[0]) for s in (0, 1, 0)]
    [-0.5, 0.0, 0.0]
    """

    constraints = {"inner": CHECKED_BY_OWNER}

    def __init__(self, inner="adagrad", **inner_hyper):
        self.inner = make(inner, **inner_hyper)
        Learner.__init__(self)
        self.hyper = {"inner": self.inner.name, **self.inner.hyper}

    def init_state(self, theta0):
        self.inner.reset(theta0)
        return {"frozen": False, "inner": self.inner.state}

    def update(self, obs, grad):
        self.state["frozen"] = self.state["frozen"] or after_switch(obs)
        if self.state["frozen"]:
            return np.zeros_like(grad)
        return self.inner.step(obs)

    def load_state_dict(self, state_dict):
        super().load_state_dict(state_dict)
        self.inner.state = self.state["inner"]
