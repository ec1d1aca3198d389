"""What a scenario is: its segments, env options and worlds, as validated dataclasses (`load_scenario` in
`cqp_env.scenarios` builds them from a file, adding its file, line and key path to every error)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cqp_env.crf.loss_file import NAMES, LossChoice
from cqp_env.sources.spec import SourceSpec

WORLD_RANGES = {"training": 1000, "calibration": 2000, "evaluation": 3000}  # docs/design.md "World seeds"
WORLDS = ("fixed", *WORLD_RANGES)
RANGE_SEGMENTS, RANGE_RUN_SEEDS = 10, 100  # base + 10·k + i stays inside its range of 1000 seeds


def range_world_seed(worlds: str, run_seed: int, segment: int = 0) -> int:
    """The world seed of segment i for run seed k in the range `worlds`: base + 10·k + i."""
    return WORLD_RANGES[worlds] + RANGE_SEGMENTS * int(run_seed) + int(segment)


class ScenarioError(ValueError):
    """A scenario is malformed; the message names file, line, key path and the offending value."""


class EnvOptionError(ValueError):
    """An env option with a bad value: `field`, `reason` ("must be …") and the `value` received."""

    def __init__(self, field_name: str, reason: str, value):
        super().__init__(f"{field_name} {reason}, got {value!r}")
        self.field, self.reason, self.value = field_name, reason, value


@dataclass(frozen=True)
class EnvOptions:
    """Options of SegmentationStream a scenario may set (keyword arguments of the env override them); every
    value is checked here, once, whether it comes from a scenario file or from the env's keyword arguments."""

    B: int = 5
    gradient: str = "autodiff"
    iterations: int = 25
    pairwise: str = "constant"
    loss: str = "thesis"       # thesis | thesis-per-step | tuned | path of a loss file (cqp_env.crf.loss_file)
    loss_weights: dict = field(default_factory=dict)  # field overrides on top of the named loss
    eval_every: int = 1
    max_delta: float = 1.0
    theta_limit: float = 100.0
    reward: str = "after"      # "after": −loss after the update (one forward solve); "before": −obs loss (free)
    on_divergence: str = "raise"    # "raise": FloatingPointError; "end": terminate with −divergence_penalty
    divergence_penalty: float = 1000.0

    def __post_init__(self):
        for name, choices in ENV_CHOICES.items():
            if getattr(self, name) not in choices:
                raise EnvOptionError(name, f"must be one of {', '.join(choices)}", getattr(self, name))
        for name in ("B", "iterations", "eval_every"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise EnvOptionError(name, "must be an integer ≥ 1", value)
        for name in ("max_delta", "theta_limit", "divergence_penalty"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.number)) or not math.isfinite(value) \
                    or value <= 0:
                raise EnvOptionError(name, "must be a finite number > 0", value)
        if not isinstance(self.loss, str) or not self.loss:
            raise EnvOptionError("loss", f"must be one of {', '.join(NAMES)} or the path of a loss file", self.loss)
        if not isinstance(self.loss_weights, dict):
            raise EnvOptionError("loss_weights", "must be a mapping of LossWeights fields", self.loss_weights)


ENV_CHOICES = {"gradient": ("autodiff", "fd"), "pairwise": ("constant", "contrast"), "reward": ("after", "before"),
               "on_divergence": ("raise", "end")}
# options a run's key leaves out at their defaults, so results written before they existed are still reused
KEY_NEUTRAL_DEFAULTS = {"on_divergence": "raise", "divergence_penalty": 1000.0}


@dataclass(frozen=True)
class Segment:
    """One stretch of the stream: frames [start, stop) of a source, joined to the previous one abruptly or gradually."""

    name: str
    kind: str                 # "problems" | "prepared" | "synthetic" | "kitti"
    spec: SourceSpec | None   # source with resolved paths (None for problems)
    start: int
    stop: int
    seed: int
    blend: int = 0            # 0 = abrupt switch, k = gradual over the first k frames
    knobs: dict = field(default_factory=dict)
    stand_in: SourceSpec | None = None

    @property
    def frames(self) -> int:
        """Number of frames the segment contributes."""
        return self.stop - self.start


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: segments in stream order plus what to run and report."""

    name: str
    segments: tuple
    env: EnvOptions
    learners: tuple
    seeds: tuple
    metrics: tuple
    recovery_frames: int = 50
    description: str = ""
    path: Path | None = None
    worlds: str = "fixed"
    # read once with the file and carried to the runs, so that nothing reads the file or the loss file again:
    # the document as written (a run's record under OUT/.scenarios/ is made from it) and the loss `env` names
    document: dict | None = field(default=None, compare=False, repr=False)
    loss: LossChoice | None = field(default=None, compare=False, repr=False)

    @property
    def frames(self) -> int:
        """Length of the stream in frames."""
        return sum(s.frames for s in self.segments)

    def world_seeds(self, run_seed=None) -> tuple:
        """The world seed of each segment for run seed k: its own `seed` under `worlds: fixed`, else
        base + 10·k + i for segment i (base 1000 training, 2000 calibration, 3000 evaluation)."""
        if self.worlds == "fixed":
            return tuple(s.seed for s in self.segments)
        if len(self.segments) > RANGE_SEGMENTS:
            raise ValueError(f"scenario {self.name!r}: worlds from a range take at most {RANGE_SEGMENTS} segments, "
                             f"it has {len(self.segments)}")
        if run_seed is None or not 0 <= int(run_seed) < RANGE_RUN_SEEDS:
            raise ValueError(f"scenario {self.name!r} takes its worlds from the {self.worlds} range: it needs a run "
                             f"seed in 0..{RANGE_RUN_SEEDS - 1}, got {run_seed!r}")
        return tuple(range_world_seed(self.worlds, run_seed, i) for i in range(len(self.segments)))

    def switch_frames(self) -> list:
        """Stream index of the first frame of every segment after the first (where a switch starts)."""
        starts, total = [], 0
        for segment in self.segments:
            if total:
                starts.append(total)
            total += segment.frames
        return starts
