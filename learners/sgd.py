"""Stochastic gradient descent at a fixed rate, with torch.optim.SGD's momentum, dampening, Nesterov and
weight decay (L2)."""
import numpy as np

from learners.registry import register
from learners.protocol import BOOLEAN, Interval, Learner


def sgd_step(buf, grad, theta, *, lr, momentum, dampening, nesterov, weight_decay, first):
    """One torch.optim.SGD step: returns (ΔΘ, new momentum buffer); pure."""
    d_p = grad + weight_decay * theta if weight_decay else grad
    if momentum:
        buf = d_p.copy() if first else buf * momentum + (1 - dampening) * d_p
        d_p = d_p + momentum * buf if nesterov else buf
    return -lr * d_p, buf


@register("sgd")
class SGD(Learner):
    """Θ ← Θ − lr·∇ (plus momentum); fixed rate, so it keeps adapting but must be tuned per scenario.

    Parameters
    ----------
    lr : float, default 0.01
        the fixed learning rate.
    momentum : float, default 0.0
        momentum factor (0 = none).
    dampening : float, default 0.0
        dampening of the momentum's gradient term.
    nesterov : bool, default False
        Nesterov momentum.
    weight_decay : float, default 0.0
        L2 penalty: weight_decay·Θ is added to the gradient.

    Examples
    --------
    >>> import learners
    >>> opt = learners.make("sgd", lr=0.1)
    >>> opt.reset([1.0]); opt.step({"theta": [1.0], "grad": [2.0], "loss": 0.0})
    array([-0.2])
    """

    constraints = {
        "lr": Interval(0.0, None, "neither"),
        "momentum": Interval(0.0, None, "left"),
        "dampening": Interval(0.0, 1.0, "both"),
        "nesterov": BOOLEAN,
        "weight_decay": Interval(0.0, None, "left"),
    }

    def __init__(self, lr=0.01, momentum=0.0, dampening=0.0, nesterov=False, weight_decay=0.0):
        super().__init__(lr=lr, momentum=momentum, dampening=dampening, nesterov=nesterov, weight_decay=weight_decay)
        if nesterov and (momentum <= 0 or dampening != 0):
            raise ValueError(f"SGD: nesterov=True needs momentum > 0 and dampening = 0, got momentum={momentum!r}, "
                             f"dampening={dampening!r}")

    def init_state(self, theta0):
        return {"momentum_buffer": np.zeros_like(theta0)}

    def update(self, obs, grad):
        theta = self._vector(obs, "theta") if self.hyper["weight_decay"] else grad
        delta, self.state["momentum_buffer"] = sgd_step(
            self.state["momentum_buffer"], grad, theta, first=self.state["steps"] == 0, **self.hyper)
        return delta
