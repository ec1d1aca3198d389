"""`DriftDetector`: the River-style interface of the change detectors, `update(x)` and `drift_detected`."""
from __future__ import annotations

import math

from learners.state import Stateful


class DriftDetector(Stateful):
    """Base: hyperparameters validated in ``__init__``, state in ``self.state`` (JSON-able via `state_dict`)."""

    name = "detector"
    kind = "detector"

    def __init__(self, **hyper):
        super().__init__(**hyper)
        self.reset()

    @property
    def drift_detected(self) -> bool:
        """True right after the `update` that detected a change."""
        return self.state["drift_detected"]

    def update(self, x) -> "DriftDetector":
        """Feed one value of the stream; `drift_detected` says whether it completed a change."""
        x = float(x)
        if not math.isfinite(x):
            raise ValueError(f"{type(self).__name__}.update: value must be finite, got {x!r}")
        self.state["drift_detected"] = self._update(x)
        return self

    def reset(self) -> None:
        """Forget the stream seen so far."""
        self.state = {"drift_detected": False, **self._initial_state()}
