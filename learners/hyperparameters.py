"""Hyperparameter validation shared by learners and change detectors: allowed intervals and choices, with a close
match for a mistyped name."""
from __future__ import annotations

import difflib
import math
import numbers
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Interval:
    """Allowed values of a numeric hyperparameter: a real (or integer) interval, ends open or closed."""

    low: float | None = None
    high: float | None = None
    closed: str = "both"  # "both", "left", "right" or "neither"
    integer: bool = False

    def __post_init__(self):
        """An interval that no value can lie in, or an unknown `closed`, is a mistake of its declaration."""
        if self.closed not in CLOSED:
            raise ValueError(f"Interval: closed must be one of {', '.join(CLOSED)}, got {self.closed!r}")
        for name in ("low", "high"):
            end = getattr(self, name)
            if end is not None and (isinstance(end, bool) or not isinstance(end, numbers.Real) or math.isnan(end)):
                raise ValueError(f"Interval: {name} must be a real number or None, got {end!r}")
        if self.low is not None and self.high is not None and not self.low < self.high:
            raise ValueError(f"Interval: low must be < high, got low={self.low!r}, high={self.high!r}")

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


CLOSED = ("both", "left", "right", "neither")
BOOLEAN = "boolean"  # constraint of a True/False hyperparameter
# constraint of a hyperparameter its owner checks itself in __init__ (not None: in scikit-learn's constraints
# None means "None is a valid value")
CHECKED_BY_OWNER = "checked by the owner"


def did_you_mean(word: str, options) -> str:
    """" (did you mean 'x'?)" for the closest of ``options`` to a mistyped ``word``, else ""."""
    close = difflib.get_close_matches(str(word), list(options), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def check_hyperparameters(owner, constraints: dict, hyper: dict) -> None:
    """Raise naming the parameter and the value when ``hyper`` breaks ``constraints`` (`CHECKED_BY_OWNER`: the
    owner checks it itself)."""
    for key, value in hyper.items():
        if key not in constraints:
            raise TypeError(f"{type(owner).__name__}: unknown hyperparameter {key!r}{did_you_mean(key, constraints)}; "
                            f"accepted: {', '.join(constraints)}")
        rule = constraints[key]
        if rule == CHECKED_BY_OWNER:
            continue
        if rule == BOOLEAN:
            ok, expected = isinstance(value, (bool, np.bool_)), "a boolean"
        elif not isinstance(rule, Interval):
            raise TypeError(f"{type(owner).__name__}.constraints[{key!r}] must be an Interval, BOOLEAN or "
                            f"CHECKED_BY_OWNER, got {rule!r}")
        else:
            ok, expected = rule.contains(value), str(rule)
        if not ok:
            raise ValueError(f"{type(owner).__name__}: hyperparameter {key!r} must be {expected}, got {value!r}")


def parse_choice(owner, key: str, value, choices: tuple) -> None:
    """Raise naming the parameter when ``value`` is not one of ``choices``."""
    if value not in choices:
        raise ValueError(f"{type(owner).__name__}: hyperparameter {key!r} must be one of {choices}, got {value!r}")
