"""ADAGRAD (Duchi et al. 2011), the thesis's learner (Eq. 4.11/4.12), with torch.optim.Adagrad's semantics."""
import numpy as np

from learners.registry import register
from learners.protocol import Interval, Learner


def adagrad_step(state_sum, step, grad, theta, *, lr, lr_decay, weight_decay, eps):
    """One torch.optim.Adagrad step (``step`` counts from 1): returns (ΔΘ, new accumulator G); pure.

    G ← G + ∇²; ΔΘ = −lr_t ∇ / (√G + eps) with lr_t = lr / (1 + (step − 1)·lr_decay) — Eq. 4.12 with
    Diag(G)^(−1/2) regularised by eps.
    """
    if weight_decay:
        grad = grad + weight_decay * theta
    clr = lr / (1 + (step - 1) * lr_decay)
    state_sum = state_sum + grad * grad
    return -clr * (grad / (np.sqrt(state_sum) + eps)), state_sum


@register("adagrad")
class Adagrad(Learner):
    """Per-parameter rate η/√(Σ∇²): fast at first, ever slower (so it stops adapting after a while).

    η = 0.037 by default, the thesis's global learning rate; other defaults are torch's.

    Parameters
    ----------
    lr : float, default 0.037
        base learning rate η (the thesis's 0.037).
    lr_decay : float, default 0.0
        η is divided by 1 + (t − 1)·lr_decay at step t (torch's).
    weight_decay : float, default 0.0
        L2 penalty: weight_decay·Θ is added to the gradient.
    initial_accumulator_value : float, default 0.0
        start value of the accumulator G of squared gradients.
    eps : float, default 1e-10
        added to √G in the denominator.

    Examples
    --------
    >>> import learners
    >>> opt = learners.make("adagrad")
    >>> opt.reset([1.0, 1.0]); opt.step({"theta": [1.0, 1.0], "grad": [3.0, -0.5], "loss": 0.0})
    array([-0.037,  0.037])
    """

    constraints = {
        "lr": Interval(0.0, None, "neither"),
        "lr_decay": Interval(0.0, None, "left"),
        "weight_decay": Interval(0.0, None, "left"),
        "initial_accumulator_value": Interval(0.0, None, "left"),
        "eps": Interval(0.0, None, "left"),
    }

    def __init__(self, lr=0.037, lr_decay=0.0, weight_decay=0.0, initial_accumulator_value=0.0, eps=1e-10, **extra):
        # ``extra``: hyperparameters a subclass adds (validated against its own ``constraints``)
        super().__init__(lr=lr, lr_decay=lr_decay, weight_decay=weight_decay,
                         initial_accumulator_value=initial_accumulator_value, eps=eps, **extra)

    def init_state(self, theta0):
        return {"sum": np.full_like(theta0, self.hyper["initial_accumulator_value"]), "adagrad_steps": 0}

    def adagrad_update(self, obs, grad):
        """ΔΘ of one ADAGRAD step on ``self.state`` (shared by the variants that reset the accumulator)."""
        hyper = self.hyper
        theta = self._vector(obs, "theta") if hyper["weight_decay"] else grad
        self.state["adagrad_steps"] += 1
        delta, self.state["sum"] = adagrad_step(
            self.state["sum"], self.state["adagrad_steps"], grad, theta,
            lr=hyper["lr"], lr_decay=hyper["lr_decay"], weight_decay=hyper["weight_decay"], eps=hyper["eps"])
        return delta

    def reset_accumulator(self) -> None:
        """G ← initial value (0 by default), as in Algorithm 6 line 15; the rate decay restarts too."""
        self.state["sum"] = np.full_like(self.state["sum"], self.hyper["initial_accumulator_value"])
        self.state["adagrad_steps"] = 0

    update = adagrad_update
