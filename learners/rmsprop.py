"""RMSprop (Tieleman & Hinton 2012) with torch.optim.RMSprop's names, defaults, momentum and centering."""
import numpy as np

from learners.registry import register
from learners.protocol import BOOLEAN, Interval, Learner


def rmsprop_step(square_avg, grad_avg, buf, grad, theta, *, lr, alpha, eps, weight_decay, momentum, centered):
    """One torch.optim.RMSprop step: returns (ΔΘ, new E[∇²], new E[∇], new momentum buffer); pure."""
    if weight_decay:
        grad = grad + weight_decay * theta
    square_avg = square_avg * alpha + (1 - alpha) * grad * grad
    if centered:
        grad_avg = grad_avg + (1 - alpha) * (grad - grad_avg)
        avg = np.sqrt(square_avg - grad_avg * grad_avg) + eps
    else:
        avg = np.sqrt(square_avg) + eps
    if momentum > 0:
        buf = buf * momentum + grad / avg
        return -lr * buf, square_avg, grad_avg, buf
    return -lr * (grad / avg), square_avg, grad_avg, buf


@register("rmsprop")
class RMSprop(Learner):
    """Rate lr/√E[∇²] with an exponential average (``alpha``): forgets old gradients, keeps adapting.

    Parameters
    ----------
    lr : float, default 0.01
        learning rate.
    alpha : float, default 0.99
        decay of the running average of ∇².
    eps : float, default 1e-08
        added to the denominator.
    weight_decay : float, default 0.0
        L2 penalty: weight_decay·Θ is added to the gradient.
    momentum : float, default 0.0
        momentum factor (0 = none).
    centered : bool, default False
        divide by the centred variance estimate instead.

    Examples
    --------
    >>> import learners
    >>> opt = learners.make("rmsprop", lr=0.01)
    >>> opt.reset([0.0]); float(opt.step({"theta": [0.0], "grad": [2.0], "loss": 0.0})[0])
    -0.0999...
    """

    constraints = {
        "lr": Interval(0.0, None, "neither"),
        "alpha": Interval(0.0, 1.0, "both"),
        "eps": Interval(0.0, None, "left"),
        "weight_decay": Interval(0.0, None, "left"),
        "momentum": Interval(0.0, None, "left"),
        "centered": BOOLEAN,
    }

    def __init__(self, lr=0.01, alpha=0.99, eps=1e-8, weight_decay=0.0, momentum=0.0, centered=False):
        super().__init__(lr=lr, alpha=alpha, eps=eps, weight_decay=weight_decay, momentum=momentum,
                         centered=centered)

    def init_state(self, theta0):
        zeros = np.zeros_like(theta0)
        return {"square_avg": zeros, "grad_avg": zeros.copy(), "momentum_buffer": zeros.copy()}

    def update(self, obs, grad):
        theta = self._vector(obs, "theta") if self.hyper["weight_decay"] else grad
        state = self.state
        delta, state["square_avg"], state["grad_avg"], state["momentum_buffer"] = rmsprop_step(
            state["square_avg"], state["grad_avg"], state["momentum_buffer"], grad, theta, **self.hyper)
        return delta
