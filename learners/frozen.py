"""The frozen learner: Θ never changes — the thesis's fixed-parameter CQP baseline."""
import numpy as np

from learners.registry import register
from learners.protocol import Learner


@register("frozen")
class Frozen(Learner):
    """Always returns ΔΘ = 0, whatever the gradient.

    Parameters
    ----------
    (none: ΔΘ = 0 needs no setting)

    Examples
    --------
    >>> import learners
    >>> learners.make("frozen").reset([1.0, 2.0])
    """

    def update(self, obs, grad):
        return np.zeros_like(grad)
