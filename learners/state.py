"""`Stateful`: validated hyperparameters and the JSON-able snapshot (`state_dict` / `load_state_dict`) of everything
in `learners` that carries run-time state, learners and change detectors alike."""
from __future__ import annotations

import numpy as np

from learners.hyperparameters import check_hyperparameters


class Stateful:
    """Hyperparameters checked against ``constraints`` in ``__init__`` (kept in ``self.hyper``), run-time state in
    ``self.state`` (a dict of numpy arrays and scalars), saved and restored exactly by `state_dict`."""

    name = "stateful"  # the registered name of the learner or detector
    kind = "object"    # "learner" or "detector", for error messages
    constraints: dict = {}

    def __init__(self, **hyper):
        check_hyperparameters(self, self.constraints, hyper)
        self.hyper = dict(hyper)

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.hyper.items())
        return f"{type(self).__name__}({args})"

    def state_dict(self) -> dict:
        """JSON-able snapshot (name, hyperparameters, state); `load_state_dict` restores it exactly."""
        return {"name": self.name, "hyper": encode(self.hyper), "state": encode(self.state)}

    def load_state_dict(self, state_dict: dict) -> None:
        """Restore a snapshot taken by `state_dict` of an object with the same name and hyperparameters."""
        if state_dict.get("name") != self.name:
            raise ValueError(f"{self.name}.load_state_dict: snapshot is of {self.kind} {state_dict.get('name')!r}")
        hyper = decode(state_dict.get("hyper"))
        if hyper != decode(encode(self.hyper)):
            raise ValueError(f"{self.name}.load_state_dict: snapshot hyperparameters {hyper} differ from {self.hyper}")
        self.state = decode(state_dict["state"])


def encode(value):
    """Numpy arrays -> tagged lists, tuples -> lists, recursively, so that json.dumps accepts the result."""
    if isinstance(value, np.ndarray):
        return {"__ndarray__": value.ravel().tolist(), "dtype": value.dtype.str, "shape": list(value.shape)}
    if isinstance(value, dict):
        return {str(k): encode(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return {"__tuple__": [encode(v) for v in value]} if isinstance(value, tuple) else [encode(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def decode(value):
    """Inverse of `encode`."""
    if isinstance(value, dict):
        if "__ndarray__" in value:
            return np.array(value["__ndarray__"], dtype=np.dtype(value["dtype"])).reshape(value["shape"])
        if "__tuple__" in value:
            return tuple(decode(v) for v in value["__tuple__"])
        return {k: decode(v) for k, v in value.items()}
    if isinstance(value, list):
        return [decode(v) for v in value]
    return value
