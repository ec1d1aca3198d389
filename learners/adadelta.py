"""ADADELTA (Zeiler 2012) with torch.optim.Adadelta's names, defaults and update order."""
import numpy as np

from learners.registry import register
from learners.protocol import Interval, Learner


def adadelta_step(square_avg, acc_delta, grad, theta, *, lr, rho, eps, weight_decay):
    """One torch.optim.Adadelta step: returns (ΔΘ, new E[∇²], new E[Δx²]); pure."""
    if weight_decay:
        grad = grad + weight_decay * theta
    square_avg = square_avg * rho + (1 - rho) * grad * grad
    step = np.sqrt(acc_delta + eps) / np.sqrt(square_avg + eps) * grad
    acc_delta = acc_delta * rho + (1 - rho) * step * step
    return -lr * step, square_avg, acc_delta


@register("adadelta")
class Adadelta(Learner):
    """Rate from running averages of ∇² and of past steps: no decay to zero, so it keeps adapting.

    Parameters
    ----------
    lr : float, default 1.0
        factor on the step (torch's 1.0).
    rho : float, default 0.9
        decay of the running averages.
    eps : float, default 1e-06
        added inside the square roots.
    weight_decay : float, default 0.0
        L2 penalty: weight_decay·Θ is added to the gradient.

    Examples
    --------
    >>> import learners
    >>> opt = learners.make("adadelta")
    >>> opt.reset([0.0]); float(opt.step({"theta": [0.0], "grad": [1.0], "loss": 0.0})[0])
    -0.0031622...
    """

    constraints = {
        "lr": Interval(0.0, None, "neither"),
        "rho": Interval(0.0, 1.0, "both"),
        "eps": Interval(0.0, None, "left"),
        "weight_decay": Interval(0.0, None, "left"),
    }

    def __init__(self, lr=1.0, rho=0.9, eps=1e-6, weight_decay=0.0):
        super().__init__(lr=lr, rho=rho, eps=eps, weight_decay=weight_decay)

    def init_state(self, theta0):
        return {"square_avg": np.zeros_like(theta0), "acc_delta": np.zeros_like(theta0)}

    def update(self, obs, grad):
        theta = self._vector(obs, "theta") if self.hyper["weight_decay"] else grad
        delta, self.state["square_avg"], self.state["acc_delta"] = adadelta_step(
            self.state["square_avg"], self.state["acc_delta"], grad, theta, **self.hyper)
        return delta
