"""COCOB-Backprop (Orabona & Tommasi 2017, "Training deep networks without learning rates through coin
betting"): parameter-free, no learning rate at all."""
import numpy as np

from learners.registry import register
from learners.protocol import Interval, Learner


def cocob_step(state, neg_grad, theta, *, alpha):
    """One COCOB-Backprop step (their Algorithm 2; ``neg_grad`` = −∇): returns (ΔΘ, new state); pure.

    Each parameter bets a fraction of its "wealth" L + Reward on the sign of the summed negative
    gradients: Θ = Θ0 + θ_sum / (L · max(G + L, α·L)) · (L + Reward).
    """
    max_abs = np.maximum(state["max_abs"], np.abs(neg_grad))
    abs_sum = state["abs_sum"] + np.abs(neg_grad)
    reward = np.maximum(state["reward"] + (theta - state["theta0"]) * neg_grad, 0.0)
    grad_sum = state["grad_sum"] + neg_grad
    bet = grad_sum / (max_abs * np.maximum(abs_sum + max_abs, alpha * max_abs)) * (max_abs + reward)
    new = {"theta0": state["theta0"], "max_abs": max_abs, "abs_sum": abs_sum, "reward": reward, "grad_sum": grad_sum}
    return state["theta0"] + bet - theta, new


@register("cocob")
class COCOB(Learner):
    """COCOB-Backprop; ``alpha`` (default 100, the paper's) caps the bet early on, ``eps`` is L's start value.

    Θ is a function of the gradients seen, so ΔΘ also undoes any change the environment made to Θ
    (e.g. clipping) since the last step.

    Parameters
    ----------
    alpha : float, default 100.0
        caps the bet while few gradients were seen (the paper's 100).
    eps : float, default 1e-08
        start value of the running maximum L of |∇|.

    Examples
    --------
    >>> import learners
    >>> opt = learners.make("cocob")
    >>> opt.reset([0.0])
    >>> theta = np.array([0.0])
    >>> for _ in range(2000):  # f(θ) = |θ − 2|
    ...     theta = theta + opt.step({"theta": theta, "grad": np.sign(theta - 2), "loss": 0.0})
    >>> bool(abs(theta[0] - 2) < 0.1)
    True
    """

    constraints = {"alpha": Interval(0.0, None, "neither"), "eps": Interval(0.0, None, "neither")}

    def __init__(self, alpha=100.0, eps=1e-8):
        super().__init__(alpha=alpha, eps=eps)

    def init_state(self, theta0):
        zeros = np.zeros_like(theta0)
        return {"theta0": theta0.copy(), "max_abs": np.full_like(theta0, self.hyper["eps"]),
                "abs_sum": zeros, "reward": zeros.copy(), "grad_sum": zeros.copy()}

    def update(self, obs, grad):
        theta = self._vector(obs, "theta")
        keys = ("theta0", "max_abs", "abs_sum", "reward", "grad_sum")
        delta, new = cocob_step({k: self.state[k] for k in keys}, -grad, theta, alpha=self.hyper["alpha"])
        self.state.update(new)
        return delta
