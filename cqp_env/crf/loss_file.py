"""Named losses and loss files: what a scenario's `env: {loss: ...}` names, resolved to LossWeights.

- `thesis`: Table 4.1 with one regulariser per window (`reg_share: window`, the default: docs/design.md "Decisions");
- `thesis-per-step`: Table 4.1 with the whole regulariser at every per-frame step (the other reading of Eq. 4.10
  and Algorithm 6);
- `tuned`: the loss file shipped in `cqp_env/losses/tuned.yaml`, written by `cqp-env tune-loss`;
- a PATH to a loss file: YAML with `alpha` and `lam` (7 numbers each, `unknown` last and 0), `lam_laser`,
  `reg`, `reg_share` (`step` | `window` | `seen`) and `provenance` (a mapping: how the weights were found).

The env option `loss_weights` overrides single fields on top of the named loss. Results record the name,
the file and a digest of the weights that ran (`LossChoice.record`).

>>> from cqp_env.crf.loss_file import resolve_loss
>>> resolve_loss("thesis-per-step", {"reg": 0.1}).weights.reg_share
'step'
"""
from __future__ import annotations

import dataclasses
import difflib
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from cqp_env.core.classes import N_CLASSES
from cqp_env.crf.loss import REG_SHARES, LossWeights
from cqp_env.core.storage import write_text_atomic

TUNED_PATH = Path(__file__).resolve().parents[1] / "losses" / "tuned.yaml"  # data, beside the packages
BUILT_IN = {"thesis": LossWeights(), "thesis-per-step": LossWeights(reg_share="step")}
NAMES = (*BUILT_IN, "tuned")
FILE_KEYS = ("alpha", "lam", "lam_laser", "reg", "reg_share", "provenance")


@dataclass(frozen=True)
class LossChoice:
    """A resolved loss: its name (or file path), the weights that run (overrides applied) and where they came from."""

    name: str
    weights: LossWeights
    path: str | None = None
    overrides: dict = field(default_factory=dict)
    provenance: dict = field(default_factory=dict)

    @property
    def digest(self) -> str:
        """16 hex digits of the weights' content, so results under different weights are told apart."""
        return weights_digest(self.weights)

    def with_overrides(self, overrides: dict | None) -> LossChoice:
        """The same loss with `loss_weights` field overrides on top of its own; a bad field is a ValueError."""
        overrides = dict(overrides or {})
        try:
            weights = LossWeights.from_mapping({**dataclasses.asdict(self.weights), **overrides})
        except ValueError as error:
            raise ValueError(f"loss_weights {overrides!r} on loss {self.name!r}: {error}") from None
        return dataclasses.replace(self, weights=weights, overrides={**self.overrides, **overrides})

    def record(self) -> dict:
        """What a result records of the loss that ran."""
        return {"name": self.name, "path": self.path, "digest": self.digest, "overrides": dict(self.overrides),
                "weights": weights_mapping(self.weights)}


def weights_mapping(weights: LossWeights) -> dict:
    """The weights as plain YAML/JSON values (lists for α and λ)."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(weights).items()}


def weights_digest(weights: LossWeights) -> str:
    """sha256 (16 hex digits) of the weights' canonical JSON."""
    text = json.dumps(weights_mapping(weights), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def is_named(choice: str) -> bool:
    """Whether `choice` is one of the built-in names rather than a path."""
    return choice in NAMES


def resolve_loss(choice: str = "thesis", overrides: dict | None = None, base: Path | None = None) -> LossChoice:
    """The loss a scenario names (a name of NAMES, or a loss file's path relative to `base`), with the
    `loss_weights` field overrides applied; a bad name, file or field is a ValueError naming it."""
    return named_loss(choice, base).with_overrides(overrides)


def named_loss(choice: str = "thesis", base: Path | None = None) -> LossChoice:
    """The loss a name or a loss file's path names, without overrides (a loss file is read here, once)."""
    if not isinstance(choice, str) or not choice:
        raise ValueError(f"loss must be one of {', '.join(NAMES)} or the path of a loss file, got {choice!r}")
    if choice in BUILT_IN:
        weights, path, provenance = BUILT_IN[choice], None, {"source": "Table 4.1 (thesis §4.4.1)"}
    else:
        file = TUNED_PATH if choice == "tuned" else Path(base or ".").expanduser() / choice
        if choice != "tuned" and not file.exists():
            close = difflib.get_close_matches(choice, NAMES, n=1)
            raise ValueError(f"loss {choice!r}: no loss file {file}, and not one of {', '.join(NAMES)}"
                             + (f" (did you mean {close[0]!r}?)" if close else ""))
        weights, provenance = read_loss_file(file)
        path = str(file)
    return LossChoice(choice, weights, path, {}, provenance)


def read_loss_file(path) -> tuple:
    """(LossWeights, provenance) of a loss file, validated; errors name the file, the key and the value."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as error:
        raise ValueError(f"{path}: cannot read loss file ({error.strerror})") from None
    except yaml.YAMLError as error:
        raise ValueError(f"{path}: not valid YAML ({getattr(error, 'problem', error)})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: a loss file is a mapping with keys {', '.join(FILE_KEYS)}, got {data!r}")
    unknown = sorted(set(data) - set(FILE_KEYS))
    missing = [key for key in FILE_KEYS if key not in data]
    if unknown:
        raise ValueError(f"{path}: unknown key {unknown[0]!r}; a loss file has {', '.join(FILE_KEYS)}")
    if missing:
        raise ValueError(f"{path}: missing key {missing[0]!r}; a loss file has {', '.join(FILE_KEYS)}")
    for key in ("alpha", "lam"):
        value = data[key]
        if not (isinstance(value, list) and len(value) == N_CLASSES and _numbers(value)):
            raise ValueError(f"{path}: {key} must be {N_CLASSES} numbers (unknown last), got {value!r}")
        if value[-1] != 0:
            raise ValueError(f"{path}: {key}[{N_CLASSES - 1}] (unknown) must be 0, got {value[-1]!r}")
    for key in ("lam_laser", "reg"):
        if not _numbers([data[key]]):
            raise ValueError(f"{path}: {key} must be a number, got {data[key]!r}")
    if data["reg_share"] not in REG_SHARES:
        raise ValueError(f"{path}: reg_share must be one of {', '.join(REG_SHARES)}, got {data['reg_share']!r}")
    if not isinstance(data["provenance"], dict):
        raise ValueError(f"{path}: provenance must be a mapping (how the weights were found), got {data['provenance']!r}")
    try:
        weights = LossWeights(**{k: data[k] for k in FILE_KEYS if k != "provenance"})
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from None
    return weights, data["provenance"]


def write_loss_file(path, weights: LossWeights, provenance: dict) -> Path:
    """Write a loss file atomically (the weights, then their provenance)."""
    text = yaml.safe_dump({**weights_mapping(weights), "provenance": provenance}, sort_keys=False, default_flow_style=None,
                          allow_unicode=True, width=110)
    return write_text_atomic(Path(path), text)


def _numbers(values) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
