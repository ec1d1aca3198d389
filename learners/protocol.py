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

import math
import numbers
from dataclasses import dataclass

import difflib

import numpy as np


@dataclass(frozen=True)
class Interval:
    """Allowed values of a numeric hyperparameter: a real (or integer) interval, ends open or closed."""

    low: float | None = None
    high: float | None = None
    closed: str = "both"  # "both", "left", "right" or "neither"
    integer: bool = False

    def contains(self, value) -> bool:
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            return False
        if self.integer and not float(value).is_integer():
            return False
        if not math.isfinite(value):
            return False
        left_ok = self.low is None or (value >= self.low if self.closed in ("both", "left") else value > self.low)
        right_ok = self.high is None or (value <= self.high if self.closed in ("both", "right") else value < self.high)
        return left_ok and right_ok

    def __str__(self) -> str:
        kind = "an integer" if self.integer else "a real number"
        lo = "[" if self.closed in ("both", "left") else "("
        hi = "]" if self.closed in ("both", "right") else ")"
        low = "-inf" if self.low is None else f"{self.low:g}"
        high = "inf" if self.high is None else f"{self.high:g}"
        return f"{kind} in {lo}{low}, {high}{hi}"


BOOLEAN = "boolean"  # constraint of a True/False hyperparameter


def did_you_mean(word: str, options) -> str:
    """" (did you mean 'x'?)" for the closest of ``options`` to a mistyped ``word``, else ""."""
    close = difflib.get_close_matches(str(word), list(options), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def check_hyperparameters(owner, constraints: dict, hyper: dict) -> None:
    """Raise naming the parameter and the value when ``hyper`` breaks ``constraints`` (None = not checked)."""
    for key, value in hyper.items():
        if key not in constraints:
            raise TypeError(f"{type(owner).__name__}: unknown hyperparameter {key!r}{did_you_mean(key, constraints)}; "
                            f"accepted: {', '.join(constraints)}")
        rule = constraints[key]
        if rule is None:  # checked by the owner itself
            continue
        if rule == BOOLEAN:
            ok, expected = isinstance(value, (bool, np.bool_)), "a boolean"
        else:
            ok, expected = rule.contains(value), str(rule)
        if not ok:
            raise ValueError(f"{type(owner).__name__}: hyperparameter {key!r} must be {expected}, got {value!r}")


def parse_choice(owner, key: str, value, choices: tuple) -> None:
    """Raise naming the parameter when ``value`` is not one of ``choices``."""
    if value not in choices:
        raise ValueError(f"{type(owner).__name__}: hyperparameter {key!r} must be one of {choices}, got {value!r}")


class Learner:
    """Base class of a learning-rate policy: validated hyperparameters, `reset`, `step`, state I/O.

    Subclasses declare ``constraints`` (hyperparameter name -> `Interval`, `BOOLEAN`, or None when the
    subclass checks it itself), take their
    hyperparameters as keyword arguments of ``__init__`` and pass them to ``super().__init__``, and
    implement `init_state(theta0)` and `update(obs, grad) -> delta`.
    """

    name = "learner"  # set by learners.register
    constraints: dict = {}

    def __init__(self, **hyper):
        check_hyperparameters(self, self.constraints, hyper)
        self.hyper = dict(hyper)
        self.state: dict | None = None

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.hyper.items())
        return f"{type(self).__name__}({args})"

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

    # -- persistence ------------------------------------------------------------------------------
    def state_dict(self) -> dict:
        """JSON-able snapshot (name, hyperparameters, state); `load_state_dict` restores it exactly."""
        return {"name": self.name, "hyper": _encode(self.hyper), "state": _encode(self.state)}

    def load_state_dict(self, state_dict: dict) -> None:
        """Restore a snapshot taken by `state_dict` of a learner with the same name and hyperparameters."""
        if state_dict.get("name") != self.name:
            raise ValueError(f"{self.name}.load_state_dict: snapshot is of learner {state_dict.get('name')!r}")
        hyper = _decode(state_dict.get("hyper"))
        if hyper != _decode(_encode(self.hyper)):
            raise ValueError(f"{self.name}.load_state_dict: snapshot hyperparameters {hyper} differ from {self.hyper}")
        self.state = _decode(state_dict["state"])


def _encode(value):
    """Numpy arrays -> tagged lists, tuples -> lists, recursively, so that json.dumps accepts the result."""
    if isinstance(value, np.ndarray):
        return {"__ndarray__": value.ravel().tolist(), "dtype": value.dtype.str, "shape": list(value.shape)}
    if isinstance(value, dict):
        return {str(k): _encode(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return {"__tuple__": [_encode(v) for v in value]} if isinstance(value, tuple) else [_encode(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _decode(value):
    """Inverse of `_encode`."""
    if isinstance(value, dict):
        if "__ndarray__" in value:
            return np.array(value["__ndarray__"], dtype=np.dtype(value["dtype"])).reshape(value["shape"])
        if "__tuple__" in value:
            return tuple(_decode(v) for v in value["__tuple__"])
        return {k: _decode(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_decode(v) for v in value]
    return value
