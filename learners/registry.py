"""The learner registry: `register` a `Learner` class under a name, `make` one by name, list them with `available`."""
from __future__ import annotations

import inspect

from learners.protocol import Learner, did_you_mean

_REGISTRY: dict[str, type] = {}


def _canonical(name: str) -> str:
    return str(name).strip().lower().replace("_", "-")


def register(name: str):
    """Class decorator: make a `Learner` subclass available as ``make(name)``."""
    def decorate(cls):
        if not (isinstance(cls, type) and issubclass(cls, Learner)):
            raise TypeError(f"register({name!r}): {cls!r} is not a subclass of learners.Learner")
        key = _canonical(name)
        if key in _REGISTRY and _REGISTRY[key] is not cls:
            raise ValueError(f"register: a learner named {key!r} is already registered ({_REGISTRY[key].__name__})")
        cls.name = key
        _REGISTRY[key] = cls
        return cls
    return decorate


def available() -> list[str]:
    """Names accepted by `make`, sorted."""
    return sorted(_REGISTRY)


def make(name: str, **hyper) -> Learner:
    """A new learner by registered name (``-`` and ``_`` are interchangeable) with hyperparameters."""
    key = _canonical(name)
    if key not in _REGISTRY:
        raise KeyError(f"unknown learner {name!r}{did_you_mean(key, available())}; available: {', '.join(available())}")
    cls = _REGISTRY[key]
    parameters = inspect.signature(cls.__init__).parameters
    if not any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters.values()):
        accepted = [name for name in parameters if name != "self"]
        unknown = [name for name in hyper if name not in accepted]
        if unknown:
            raise TypeError(f"learner {key!r}: unknown hyperparameter {unknown[0]!r}{did_you_mean(unknown[0], accepted)}; "
                            f"accepted: {', '.join(accepted)}")
    return cls(**hyper)
