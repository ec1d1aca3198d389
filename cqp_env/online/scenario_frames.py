"""The frames of a scenario, in the order the env streams them: stream index -> ScenarioFrame (FrameProblem,
segment, switch flags), segments joined abruptly or gradually.

Gradual joins over k frames: a problems segment interpolates its numeric random_problem knobs from the
previous segment's over the k frames (weight (j+1)/(k+1) on the new knobs at blend frame j); a frame
segment mixes the two sources — blend frame j comes from the new source with probability (j+1)/(k+1),
else from the previous source's continuation (its frames after the previous segment's range, cycling
through that range when the source has no more).

The stream's seed changes the random problems drawn and the blend draws; prepared frames stay the same.
A frame segment's reference labels follow the reference rule `references` names
(`perception.references.rule_references`: `thesis`, the problems' own, by default); random problems keep theirs.
Each segment's world seed (`Scenario.world_seeds`: its own `seed`, or under a range of worlds the one run
seed k gives it) decides its simulated world and seeds its random problems.
"""
from __future__ import annotations

import copy
import os
import warnings
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from cqp_env.crf import random_problem
from cqp_env.perception.references import REFERENCE_RULES, rule_references
from cqp_env.online.source_problems import SourceProblems, require_scans
from cqp_env.scenarios import Scenario, knob_defaults


@dataclass
class ScenarioFrame:
    """One frame of the stream with where it came from and its place relative to the scenario's switches."""

    index: int                 # position in the stream
    segment: str               # scenario segment this position belongs to
    origin: str                # segment whose source produced the frame (the previous one during a blend)
    switch: bool               # first frame of a segment after the first
    after_switch: bool         # at or after the first switch
    frames_since_switch: int   # frames since the latest switch started, −1 before the first
    problem: object            # FrameProblem
    pixel_labels: np.ndarray | None = None
    source: object = None      # SourceProblems of frame segments (None for random problems)
    position: int = -1         # the frame's position in that source

    def load_frame(self):
        """The Frame behind the problem (image, scan, calibration), or None for random problems."""
        return None if self.source is None else self.source.frame(self.position)


class StandInWarning(UserWarning):
    """A scenario's KITTI drive is absent and its simulated stand-in runs instead."""


_WARNED = set()  # (segment, drive spec, stand-in spec) already warned about in this process


def warn_stand_in(segment) -> None:
    """Warn once per process that `segment`'s KITTI drive is absent and its stand-in is used."""
    key = (segment.name, str(segment.spec), str(segment.stand_in))
    if key not in _WARNED:
        _WARNED.add(key)
        warnings.warn(f"segment {segment.name!r}: KITTI drive {segment.spec.argument} is absent "
                      f"({segment.spec.folder()}); using its simulated stand-in {segment.stand_in}",
                      StandInWarning, stacklevel=3)


class ScenarioFrames:
    """Random access to the frames of a scenario for one run seed; frame sources are prepared on first use.

    `seed` is the stream's own seed (blend draws, random problems); `run_seed` is the run seed k that
    chooses the worlds when the scenario takes them from a range (`Scenario.world_seeds`).
    """

    def __init__(self, scenario: Scenario, seed: int = 0, cache_dir=None, sources=None, run_seed=None,
                 references: str = "thesis"):
        if references not in REFERENCE_RULES:
            raise ValueError(f"references: unknown rule {references!r} (known: {', '.join(REFERENCE_RULES)})")
        self.scenario, self.seed, self.references = scenario, int(seed), references
        self.world_seeds = scenario.world_seeds(run_seed)  # of each segment
        self.cache_dir = Path(cache_dir).expanduser() if cache_dir else default_cache_dir()
        # (spec, world seed) each segment reads, resolved once: a KITTI drive is looked for on disk here, not per frame
        self.source_keys = source_keys(scenario, self.world_seeds)
        # (segment, kitti spec, stand-in spec) of each segment whose KITTI drive is absent, warned once per process
        self.substitutions = []
        for k, segment in enumerate(scenario.segments):
            if segment.kind == "kitti" and self.source_keys[k][0] == segment.stand_in:
                warn_stand_in(segment)
                self.substitutions.append((segment.name, str(segment.spec), str(segment.stand_in)))
        # (spec, world seed) -> SourceProblems; they do not depend on the run seed, so streams may share them
        self._sources = {} if sources is None else sources
        self._starts = np.cumsum([0] + [s.frames for s in scenario.segments])
        switches = scenario.switch_frames()
        self._switches = np.asarray(switches, dtype=np.int64)
        rng = np.random.default_rng([self.seed, 0x5EED])
        # blend draws fixed up front so that frame(i) does not depend on the order frames are asked for
        self._from_new = {s.name: rng.random(s.blend) < (np.arange(s.blend) + 1) / (s.blend + 1)
                          for s in scenario.segments if s.blend}

    def __len__(self) -> int:
        return int(self._starts[-1])

    def segment_of(self, index: int) -> int:
        """Index of the scenario segment holding stream position `index`."""
        if not 0 <= index < len(self):
            raise IndexError(f"stream index {index} outside 0..{len(self) - 1}")
        return int(np.searchsorted(self._starts, index, side="right") - 1)

    def frame(self, index: int) -> ScenarioFrame:
        """The stream's frame at `index`."""
        k = self.segment_of(index)
        segment = self.scenario.segments[k]
        j = index - int(self._starts[k])          # position inside the segment
        passed = self._switches[self._switches <= index]
        since = int(index - passed[-1]) if len(passed) else -1
        origin, source, position = k, None, -1
        if segment.kind == "problems":
            problem = self._problem(k, j)
            labels = None
        else:
            if j < segment.blend and not self._from_new[segment.name][j]:
                origin = k - 1
                position = self._continuation(origin, j)
            else:
                position = segment.start + j
            source = self._source(origin)
            problem, labels = source.load(position)
            if self.references != "thesis":
                problem = copy.copy(problem)
                problem.agree, problem.differ = rule_references(problem, self.references)
        return ScenarioFrame(index, segment.name, self.scenario.segments[origin].name, k > 0 and j == 0,
                           len(passed) > 0, since, problem, labels, source, position)

    def prepare(self):
        """Prepare (perception + cache) every frame source of the scenario now rather than on first use."""
        for k, segment in enumerate(self.scenario.segments):
            if segment.kind != "problems":
                self._source(k)

    def _problem(self, k: int, j: int):
        segment = self.scenario.segments[k]
        knobs = dict(segment.knobs)
        if j < segment.blend:
            knobs = blend_knobs(self.scenario.segments[k - 1].knobs, knobs, (j + 1) / (segment.blend + 1))
        m = int(knobs.pop("m"))
        entropy = [self.seed, self.world_seeds[k], segment.start + j]
        seed = int(np.random.SeedSequence(entropy).generate_state(1)[0])
        problem = random_problem(m, seed=seed, **knobs)
        problem.meta.update({"segment": segment.name, "segment_frame": segment.start + j})
        return problem

    def _continuation(self, previous: int, j: int) -> int:
        """Source position of blend frame j drawn from the source of segment `previous`."""
        segment = self.scenario.segments[previous]
        available = self._source(previous).frames
        position = segment.stop + j
        if position < available:
            return position
        return segment.start + (j % segment.frames)

    def _source(self, k: int):
        """The SourceProblems of segment k; segments reading the same source in the same world share one."""
        segment = self.scenario.segments[k]
        key = self.source_keys[k]
        if key not in self._sources:
            require_scans(key[0], f"segment {segment.name!r}")
            self._sources[key] = SourceProblems(key[0], frames=self.source_frames()[key], seed=key[1],
                                                cache_dir=self.cache_dir)
        source = self._sources[key]
        if source.frames < segment.stop:
            raise ValueError(f"segment {segment.name!r}: source {key[0]} has {source.frames} frames, "
                             f"the scenario asks for frames up to {segment.stop}")
        return source

    def source_frames(self) -> dict:
        """{(spec, world seed): frames read from it} of every frame source: the most any segment reading it needs."""
        needs = {}
        for k, key in enumerate(self.source_keys):
            if key is not None:
                needs[key] = max(needs.get(key, 0), self._frames_needed(k))
        return needs

    def _frames_needed(self, k: int) -> int:
        """Frames segment k reads from its source: its range plus what a following gradual join may draw."""
        segments = self.scenario.segments
        following = segments[k + 1].blend if k + 1 < len(segments) else 0
        return segments[k].stop + following


def source_keys(scenario: Scenario, world_seeds) -> tuple:
    """(spec, world seed) that each segment reads in the given worlds: a KITTI drive by its folder, or its
    stand-in when the drive is absent; None for random problems."""
    keys = []
    for segment, world_seed in zip(scenario.segments, world_seeds):
        if segment.kind == "problems":
            keys.append(None)
            continue
        spec = segment.spec
        if segment.kind == "kitti":
            folder = spec.folder()
            spec = replace(spec, argument=str(folder)) if folder.exists() else segment.stand_in
        keys.append((spec, world_seed))
    return tuple(keys)


def blend_knobs(old: dict, new: dict, t: float) -> dict:
    """Knobs at weight t on `new`: numbers and equal-shape lists interpolate (a knob given on one side only
    starts from random_problem's default), anything else switches at t ≥ 0.5."""
    defaults = knob_defaults()
    blended = {}
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key, defaults.get(key)), new.get(key, defaults.get(key))
        if _numeric(a) and _numeric(b) and np.shape(a) == np.shape(b):
            value = (1 - t) * np.asarray(a, dtype=np.float64) + t * np.asarray(b, dtype=np.float64)
            value = value.tolist() if np.ndim(value) else float(value)
            integers = all(isinstance(v, int) and not isinstance(v, bool) for v in (a, b))
            blended[key] = int(round(value)) if integers else value
        else:
            blended[key] = b if t >= 0.5 else a
    return {k: v for k, v in blended.items() if v is not None}


def _numeric(value) -> bool:
    array = np.asarray(value)
    return array.dtype.kind in "if"


def results_cache_dir(out) -> Path:
    """Where a command writing its results into OUT caches prepared frames unless told otherwise: OUT/.cache."""
    return Path(out) / ".cache"


def default_cache_dir() -> Path:
    """Where prepared frames are cached unless a run says otherwise: $CQP_ENV_CACHE or ~/.cache/cqp-env."""
    return Path(os.environ.get("CQP_ENV_CACHE", Path.home() / ".cache" / "cqp-env"))
