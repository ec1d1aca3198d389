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

import ast
import importlib
import inspect

from learners.protocol import BOOLEAN, Interval, Learner, did_you_mean

__all__ = ["Learner", "Interval", "BOOLEAN", "register", "make", "make_from_spec", "check_spec", "parse_spec",
           "available", "did_you_mean"]

_REGISTRY: dict[str, type] = {}
# Modules holding the built-in learners; imported on first use of the registry.
_BUILTIN = ("frozen", "sgd", "adagrad", "adagrad_reset", "adadelta", "rmsprop", "adam", "vsgd", "cocob",
            "drift_reset", "partial")
_loaded = False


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


def _load_builtins() -> None:
    global _loaded
    if not _loaded:
        _loaded = True
        for module in _BUILTIN:
            importlib.import_module(f"learners.{module}")


def available() -> list[str]:
    """Names accepted by `make`, sorted."""
    _load_builtins()
    return sorted(_REGISTRY)


def make(name: str, **hyper) -> Learner:
    """A new learner by registered name (``-`` and ``_`` are interchangeable) with hyperparameters."""
    _load_builtins()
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


def parse_spec(spec: str) -> tuple[str, dict]:
    """Split ``"name:k=v,k=v"`` into (name, hyperparameters); values are Python literals, else strings.

    Commas inside brackets or quotes belong to the value, so ``"adam:betas=(0.8,0.99)"`` and
    ``"drift-reset:detector='adwin:delta=0.01,clock=8'"`` work.
    """
    name, _, rest = str(spec).partition(":")
    if not name.strip():
        raise ValueError(f"learner spec {spec!r}: missing learner name before ':'")
    hyper = {}
    for item in _split_top_level(rest):
        key, eq, text = item.partition("=")
        key = key.strip()
        if not eq or not key.isidentifier():
            raise ValueError(f"learner spec {spec!r}: {item!r} is not of the form key=value")
        if key in hyper:
            raise ValueError(f"learner spec {spec!r}: hyperparameter {key!r} given twice")
        hyper[key] = _literal(text.strip())
    return name.strip(), hyper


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


def _split_top_level(text: str) -> list[str]:
    items, depth, start, quote = [], 0, 0, None
    for i, char in enumerate(text):
        if quote:
            quote = None if char == quote else quote
            continue
        quote = char if char in "'\"" else None
        depth += char in "([{"
        depth -= char in ")]}"
        if char == "," and depth == 0:
            items.append(text[start:i])
            start = i + 1
    items.append(text[start:])
    return [item for item in items if item.strip()]


def _literal(text: str):
    lowered = text.lower()
    if lowered in ("true", "false", "none"):
        return {"true": True, "false": False, "none": None}[lowered]
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text
