"""Adam (Kingma & Ba 2015) with torch.optim.Adam's names, defaults, L2 weight decay and AMSGrad."""
import math

import numpy as np

from learners.registry import register
from learners.protocol import BOOLEAN, CHECKED_BY_OWNER, Interval, Learner


def adam_step(exp_avg, exp_avg_sq, max_exp_avg_sq, step, grad, theta, *, lr, betas, eps, weight_decay, amsgrad):
    """One torch.optim.Adam step (``step`` counts from 1): returns (ΔΘ, m, v, max v); pure."""
    beta1, beta2 = betas
    if weight_decay:
        grad = grad + weight_decay * theta
    exp_avg = exp_avg + (1 - beta1) * (grad - exp_avg)
    exp_avg_sq = exp_avg_sq * beta2 + (1 - beta2) * grad * grad
    bias_correction2_sqrt = math.sqrt(1 - beta2 ** step)
    if amsgrad:
        max_exp_avg_sq = np.maximum(max_exp_avg_sq, exp_avg_sq)
        denom = np.sqrt(max_exp_avg_sq) / bias_correction2_sqrt + eps
    else:
        denom = np.sqrt(exp_avg_sq) / bias_correction2_sqrt + eps
    step_size = lr / (1 - beta1 ** step)
    return -step_size * (exp_avg / denom), exp_avg, exp_avg_sq, max_exp_avg_sq


@register("adam")
class Adam(Learner):
    """Bias-corrected first and second moments of ∇; steps of about ``lr`` per component.

    Parameters
    ----------
    lr : float, default 0.001
        learning rate.
    betas : tuple of float, default (0.9, 0.999)
        decays (β1, β2) of the averages of ∇ and ∇², each in [0, 1).
    eps : float, default 1e-08
        added to the denominator.
    weight_decay : float, default 0.0
        L2 penalty: weight_decay·Θ is added to the gradient.
    amsgrad : bool, default False
        use the maximum of the past ∇² averages (AMSGrad).

    Examples
    --------
    >>> import learners
    >>> opt = learners.make("adam", lr=0.01)
    >>> opt.reset([0.0]); float(opt.step({"theta": [0.0], "grad": [5.0], "loss": 0.0})[0])
    -0.00999...
    """

    constraints = {
        "lr": Interval(0.0, None, "neither"),
        "betas": CHECKED_BY_OWNER,
        "eps": Interval(0.0, None, "left"),
        "weight_decay": Interval(0.0, None, "left"),
        "amsgrad": BOOLEAN,
    }

    def __init__(self, lr=1e-3, betas=(0.9, 0.999), eps=1e-8, weight_decay=0.0, amsgrad=False):
        unit = Interval(0.0, 1.0, "left")
        if not (isinstance(betas, (tuple, list)) and len(betas) == 2 and all(unit.contains(b) for b in betas)):
            raise ValueError(f"Adam: hyperparameter 'betas' must be a pair of reals in [0, 1), got {betas!r}")
        super().__init__(lr=lr, betas=tuple(float(b) for b in betas), eps=eps, weight_decay=weight_decay,
                         amsgrad=amsgrad)

    def init_state(self, theta0):
        zeros = np.zeros_like(theta0)
        return {"exp_avg": zeros, "exp_avg_sq": zeros.copy(), "max_exp_avg_sq": zeros.copy()}

    def update(self, obs, grad):
        theta = self._vector(obs, "theta") if self.hyper["weight_decay"] else grad
        state = self.state
        delta, state["exp_avg"], state["exp_avg_sq"], state["max_exp_avg_sq"] = adam_step(
            state["exp_avg"], state["exp_avg_sq"], state["max_exp_avg_sq"], state["steps"] + 1, grad, theta,
            **self.hyper)
        return delta
