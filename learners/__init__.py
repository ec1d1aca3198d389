"""Learning-rate policies for the online learning of Θ, behind one registry.

>>> import learners
>>> opt = learners.make("adagrad", lr=0.05)
>>> opt.reset([1.0, 1.0])
>>> opt.step({"theta": [1.0, 1.0], "grad": [0.5, -2.0], "loss": 1.0})
array([-0.05,  0.05])
>>> learners.make_from_spec("sgd:lr=0.1,momentum=0.9").hyper["momentum"]
0.9
"""
from __future__ import annotations

# the built-in learners register themselves on import
from learners import (adadelta, adagrad, adagrad_reset, adam, cocob, drift_reset, frozen,  # noqa: F401
                      partial, rmsprop, sgd, vsgd)
from learners.protocol import BOOLEAN, Interval, Learner, did_you_mean
from learners.imports import import_policies, import_policy, source_digest
from learners.registry import available, make, register
from learners.spec import parse_spec

__all__ = ["Learner", "Interval", "BOOLEAN", "register", "make", "make_from_spec", "check_spec", "parse_spec",
           "available", "did_you_mean", "import_policy", "import_policies", "source_digest"]


def make_from_spec(spec: str) -> Learner:
    """`make` from a command-line spec such as ``"adagrad:lr=0.05"`` or ``"partial:inner=adagrad,lr=0.05"``."""
    name, hyper = parse_spec(spec)
    return make(name, **hyper)


def check_spec(spec: str) -> None:
    """Build the learner of a spec once, so that a bad name or hyperparameter is a ValueError before any work."""
    try:
        make_from_spec(spec)
    except (KeyError, TypeError) as error:
        raise ValueError(f"learner spec {spec!r}: {error.args[0] if error.args else error}") from None
