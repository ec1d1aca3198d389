"""ADAGRAD with the thesis's reset rule (Algorithm 6, lines 14-15): forget G once Θ has stopped moving."""
import numpy as np

from learners.registry import register
from learners.adagrad import Adagrad
from learners.protocol import Interval


def still_steps(count, delta, threshold):
    """Updated count of consecutive steps whose every component satisfies |ΔΘ_i| < threshold."""
    return count + 1 if bool(np.all(np.abs(delta) < threshold)) else 0


@register("adagrad-reset")
class AdagradReset(Adagrad):
    """ADAGRAD whose accumulator G is set to 0 at a window end when, for each of the last ``v`` steps
    (this window's last step included), every component of ΔΘ was smaller than ``delta`` in magnitude.

    Algorithm 6 writes the interval as τ ∈ [t − v, t]; we count ``v`` steps, so the literal reading is
    ``v + 1`` here. The check runs only on steps with ``obs["window_end"]`` True (every step when the key
    is absent), after that step's update, and uses the ΔΘ this learner returned. ``state["resets"]``
    counts the resets and ``state["reset_steps"]`` lists the step numbers (1-based) at which they fired.

    Parameters
    ----------
    lr, lr_decay, weight_decay, initial_accumulator_value, eps : as `Adagrad`'s (same defaults)
    delta : float, default 0.002
        the threshold δ on every |ΔΘ| component (Algorithm 6).
    v : int, default 10
        how many consecutive steps every |ΔΘ| must stay below δ before G is reset.

    Examples
    --------
    >>> import learners
    >>> opt = learners.make("adagrad-reset", delta=0.01, v=2)
    >>> opt.reset([1.0])
    >>> for g in (1.0, 1e-4, 1e-4):
    ...     _ = opt.step({"theta": [1.0], "grad": [g], "loss": 0.0, "window_end": True})
    >>> opt.state["resets"]
    1
    """

    constraints = {**Adagrad.constraints,
                   "delta": Interval(0.0, None, "neither"),
                   "v": Interval(1, None, "left", integer=True)}

    def __init__(self, lr=0.037, lr_decay=0.0, weight_decay=0.0, initial_accumulator_value=0.0, eps=1e-10,
                 delta=0.002, v=10):
        super().__init__(lr=lr, lr_decay=lr_decay, weight_decay=weight_decay,
                         initial_accumulator_value=initial_accumulator_value, eps=eps, delta=delta, v=v)

    def init_state(self, theta0):
        return {**super().init_state(theta0), "still": 0, "resets": 0, "reset_steps": []}

    def update(self, obs, grad):
        delta = self.adagrad_update(obs, grad)
        self.state["still"] = still_steps(self.state["still"], delta, self.hyper["delta"])
        if bool(obs.get("window_end", True)) and self.state["still"] >= self.hyper["v"]:
            self.reset_accumulator()
            self.state["resets"] += 1
            self.state["reset_steps"].append(self.state["steps"] + 1)
        return delta
