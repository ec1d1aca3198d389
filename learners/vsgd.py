"""vSGD-l (Schaul, Zhang & LeCun 2013, "No more pesky learning rates"): per-parameter rates that grow and
shrink with the gradient's signal-to-noise ratio, with a finite-difference curvature estimate."""
import numpy as np

from learners.registry import register
from learners.protocol import Interval, Learner


def vsgd_step(avg, tau, grad, theta, *, h_min, lr_max):
    """One vSGD-l step after slow start: returns (ΔΘ, new moving averages, new memory τ); pure.

    ``avg`` holds per-component moving averages (weight 1/τ) of g, g², θ, θ² and θ·g. The curvature h̄ is
    the slope Cov(θ, g) / Var(θ) over that memory, floored at ``h_min``; the rate is η* = ḡ² / (h̄ v̄),
    capped at ``lr_max``, and τ ← (1 − ḡ²/v̄) τ + 1 (the paper's Algorithm 1 with this h̄ for bbprop).
    """
    w = 1.0 / tau
    avg = {key: (1 - w) * value + w * sample for (key, value), sample in zip(
        avg.items(), (grad, grad * grad, theta, theta * theta, theta * grad))}
    var_theta = avg["theta_sq"] - avg["theta"] ** 2
    cov = avg["theta_grad"] - avg["theta"] * avg["grad"]
    curvature = np.maximum(np.abs(np.divide(cov, var_theta, out=np.zeros_like(cov), where=var_theta > 0)), h_min)
    snr = np.divide(avg["grad"] ** 2, avg["grad_sq"], out=np.zeros_like(cov), where=avg["grad_sq"] > 0)
    rate = np.minimum(snr / curvature, lr_max)
    return -rate * grad, avg, (1 - snr) * tau + 1


@register("vsgd")
class VSGD(Learner):
    """vSGD-l with slow start: the first ``n0`` steps are SGD at ``lr0`` while the averages fill up
    (plain means, τ = n0 afterwards); then the adaptive rate of `vsgd_step`.

    Curvature: neither bbprop nor the same-sample finite difference of vSGD-fd (Schaul & LeCun 2013) is
    available when each step brings one gradient on a new frame, so h̄ is the regression slope of the
    gradients on Θ over the memory τ. The frame's gradient noise is independent of the Θ it is taken at,
    so it enters the slope only through the running means (tests: median error < 50 % of the true
    curvature under noise that puts the secant of two consecutive gradients off by a factor of hundreds).
    ``state["rate"]`` holds the last per-parameter rates.

    Parameters
    ----------
    n0 : int, default 10
        slow-start steps (plain SGD while the averages fill up; also the memory τ's start).
    lr0 : float, default 0.01
        the SGD rate of the slow start.
    h_min : float, default 0.01
        lower bound on the curvature estimate h̄.
    lr_max : float, default 1.0
        upper bound on the per-parameter rate.

    Examples
    --------
    >>> import learners
    >>> opt = learners.make("vsgd", n0=2)
    >>> opt.reset([0.0])
    >>> theta = np.array([0.0])
    >>> for _ in range(30):  # f(θ) = (θ − 3)², curvature 2, noiseless: h̄ = 2 exactly
    ...     theta = theta + opt.step({"theta": theta, "grad": 2 * (theta - 3), "loss": 0.0})
    >>> bool(abs(theta[0] - 3) < 1e-3)
    True
    """

    constraints = {
        "n0": Interval(1, None, "left", integer=True),
        "lr0": Interval(0.0, None, "left"),
        "h_min": Interval(0.0, None, "neither"),
        "lr_max": Interval(0.0, None, "neither"),
    }

    def __init__(self, n0=10, lr0=0.01, h_min=1e-2, lr_max=1.0):
        super().__init__(n0=n0, lr0=lr0, h_min=h_min, lr_max=lr_max)

    def init_state(self, theta0):
        zeros = np.zeros_like(theta0)
        avg = {key: zeros.copy() for key in ("grad", "grad_sq", "theta", "theta_sq", "theta_grad")}
        return {"avg": avg, "tau": np.full_like(theta0, float(self.hyper["n0"])), "rate": zeros.copy()}

    def update(self, obs, grad):
        theta = self._vector(obs, "theta")
        state, step = self.state, self.state["steps"] + 1
        if step <= self.hyper["n0"]:  # slow start: running means, fixed small rate
            w = 1.0 / step
            state["avg"] = {key: (1 - w) * value + w * sample for (key, value), sample in zip(
                state["avg"].items(), (grad, grad * grad, theta, theta * theta, theta * grad))}
            state["rate"] = np.full_like(grad, self.hyper["lr0"])
            return -self.hyper["lr0"] * grad
        delta, state["avg"], state["tau"] = vsgd_step(
            state["avg"], state["tau"], grad, theta, h_min=self.hyper["h_min"], lr_max=self.hyper["lr_max"])
        state["rate"] = np.divide(-delta, grad, out=np.zeros_like(grad), where=grad != 0)
        return delta
