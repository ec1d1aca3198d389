"""The `Learner` protocol: what every learning-rate policy of the `learners` package implements.

A learner maps the environment's observation to the Θ update ΔΘ, one call per update step of
Algorithm 6. The observation is a mapping with at least

- ``theta``  current parameters Θ (shape (d,), d = 21 for the CQP), before this step's update;
- ``grad``   the loss gradient ∇Θ on the frame being served (shape (d,));
- ``loss``   that frame's loss (float, shape () or (1,));
- ``window_end``  True on the last of the B steps of a window (Algorithm 6, line 13): window-level
  decisions such as ADAGRAD's accumulator reset are taken on that step; when the key is absent
  every step counts as a window end;
- ``after_switch``  True once the stream has passed its first scenario switch (optional; ``switch``,
  True on the first window of a new scenario segment, is the fallback).

`step` returns ΔΘ and the environment applies Θ ← Θ + ΔΘ. Hyperparameters are set in ``__init__``
only and validated there (scikit-learn style); run-time state lives in ``self.state`` (a dict of
numpy arrays and scalars) so that `state_dict` / `load_state_dict` can save and restore it exactly.
"""
from __future__ import annotations

import numpy as np

from learners.hyperparameters import BOOLEAN, CHECKED_BY_OWNER, Interval, did_you_mean
from learners.state import Stateful

__all__ = ["Learner", "Interval", "BOOLEAN", "CHECKED_BY_OWNER", "did_you_mean"]


class Learner(Stateful):
    """Base class of a learning-rate policy: validated hyperparameters, `reset`, `step`, state I/O.

    Subclasses declare ``constraints`` (hyperparameter name -> `Interval`, `BOOLEAN`, or `CHECKED_BY_OWNER`
    when the subclass checks it itself), take their
    hyperparameters as keyword arguments of ``__init__`` and pass them to ``super().__init__``, and
    implement `init_state(theta0)` and `update(obs, grad) -> delta`.
    """

    name = "learner"  # set by learners.register
    kind = "learner"

    def __init__(self, **hyper):
        super().__init__(**hyper)
        self.state: dict | None = None

    # -- run time -------------------------------------------------------------------------------
    def reset(self, theta0) -> None:
        """Start a new run from parameters Θ0 (discards all state)."""
        theta0 = np.array(theta0, dtype=np.float64)
        if theta0.ndim != 1 or not np.all(np.isfinite(theta0)):
            raise ValueError(f"{self.name}.reset: theta0 must be a finite 1-D array, got {theta0!r}")
        self.state = {"dim": int(theta0.shape[0]), "steps": 0}
        self.state.update(self.init_state(theta0))

    def step(self, obs) -> np.ndarray:
        """Return ΔΘ for this observation (see the module docstring for the keys read)."""
        if self.state is None:
            raise RuntimeError(f"{self.name}.step: call reset(theta0) before the first step")
        grad = self._vector(obs, "grad")
        delta = np.asarray(self.update(obs, grad), dtype=np.float64)
        if delta.shape != grad.shape or not np.all(np.isfinite(delta)):
            raise ValueError(f"{self.name}.step: update returned {delta!r}; expected a finite array of shape "
                             f"{grad.shape}")
        self.state["steps"] += 1
        return delta

    def _vector(self, obs, key) -> np.ndarray:
        """obs[key] as a finite float64 vector of the dimension given to `reset`."""
        if key not in obs:
            raise KeyError(f"{self.name}.step: observation has no {key!r} (keys: {sorted(obs)})")
        value = np.asarray(obs[key], dtype=np.float64)
        if value.shape != (self.state["dim"],):
            raise ValueError(
                f"{self.name}.step: obs[{key!r}] has shape {value.shape}, "
                f"expected ({self.state['dim']},) as set by reset(theta0)"
            )
        if not np.all(np.isfinite(value)):
            raise ValueError(f"{self.name}.step: obs[{key!r}] is not finite: {value}")
        return value

    def init_state(self, theta0: np.ndarray) -> dict:
        """Run-time state at the start of a run (policy-specific)."""
        return {}

    def update(self, obs, grad: np.ndarray) -> np.ndarray:
        """ΔΘ of this step; may update ``self.state`` (policy-specific)."""
        raise NotImplementedError
