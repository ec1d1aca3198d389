"""`DriftDetector`: the River-style interface of the change detectors, `update(x)` and `drift_detected`."""
from __future__ import annotations

import math

from learners.state import Stateful


class DriftDetector(Stateful):
    """Base: hyperparameters validated in ``__init__``, state in ``self.state`` (JSON-able via `state_dict`).

    Subclasses implement the hooks learners have too: `init_state()` (the state of a fresh stream) and
    `update_state(x) -> bool` (take one value, say whether it completed a change)."""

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
        self.state["drift_detected"] = self.update_state(x)
        return self

    def reset(self) -> None:
        """Forget the stream seen so far."""
        self.state = {"drift_detected": False, **self.init_state()}

    def init_state(self) -> dict:
        """Run-time state at the start of a stream (detector-specific)."""
        return {}

    def update_state(self, x: float) -> bool:
        """Take one value; whether it completed a change (detector-specific)."""
        raise NotImplementedError
