"""Frame segments of a scenario as CRF problems: `prepared:` folders are read, `synthetic:` and `kitti:`
sources are run through the perception pipeline once and cached (cqp_env.perception.cache).

Metrics are computed on pixels for KITTI frames that carry label images (a raw drive's `semantic/`, as simulated
drives written by `cqp-env synth` have; a labelled-image folder; a sequence's joined pixel labels); otherwise on
the superpixels' majority ground truth weighted by size (FrameProblem.gt, FrameProblem.size; taken from labelled
laser points on SemanticKITTI frames without pixel labels). `cqp_env.core.metrics.scoring_unit` says which.
"""
from __future__ import annotations

from pathlib import Path

from cqp_env.perception.cache import load_prepared, prepare_source, read_problem
from cqp_env.sources.spec import SourceSpec, open_source, source_has_scans


def require_scans(spec, needed_by: str) -> None:
    """Refuse a source whose frames have no laser scans (a labelled-image folder), before any frame is prepared:
    online learning needs laser references. `needed_by` names what asks, e.g. "segment 'city'"."""
    spec = SourceSpec.parse(spec)
    scans = (load_prepared(spec.folder()).manifest.get("has_scans", True) if spec.kind == "prepared"
             else source_has_scans(spec))
    if not scans:
        raise ValueError(f"{needed_by}: source {spec} has no laser scans, and online learning needs laser "
                         "references (its frames can be prepared and scored, not learnt on)")


def source_frames_spec(spec, frames: int, seed: int) -> SourceSpec:
    """The spec of the frames a source's first `frames` problems are prepared from: a simulated world takes its
    frame count and seed from the scenario segment (its other options from the spec), any other source is itself."""
    spec = SourceSpec.parse(spec)
    return spec.with_options(frames=int(frames), seed=int(seed)) if spec.kind == "synthetic" else spec


class SourceProblems:
    """The first `frames` CRF problems of one source spec, loaded from the perception cache on access (each file
    decoded once per process: cqp_env.perception.cache.read_problem)."""

    def __init__(self, spec, frames: int, seed: int = 0, cache_dir=None, progress: bool = True):
        self.spec = spec = SourceSpec.parse(spec)
        self.frames_spec = None  # the spec of the underlying frames (None for a prepared folder)
        self._opened = None
        if spec.kind == "prepared":
            self._problems = load_prepared(spec.folder())
            self.paths = None
            self.frames_spec = self._problems.manifest.get("spec")
        else:
            if cache_dir is None:
                raise ValueError(f"source {spec}: a cache folder is needed to prepare frames")
            frames_spec = source_frames_spec(spec, frames, seed)
            self.frames_spec = str(frames_spec)
            # the parsed spec, not its text, so that a simulated profile read with the scenario is not read again
            self._opened = open_source(frames_spec)
            frames = min(int(frames), len(self._opened))  # a drive may be shorter than asked
            self.paths = prepare_source(frames_spec, Path(cache_dir) / "prepared", frames=frames, progress=progress)
            self._problems = None

    @property
    def frames(self) -> int:
        """Frames available from this source."""
        return len(self.paths) if self.paths is not None else len(self._problems)

    def load(self, position: int):
        """(FrameProblem, pixel labels or None) of the frame at `position`."""
        if not 0 <= position < self.frames:
            raise IndexError(f"source {self.spec}: frame {position} outside 0..{self.frames - 1}")
        problem = read_problem(self.paths[position]) if self.paths is not None else self._problems[position]
        return problem, self._pixel_labels(position, problem)

    def _pixel_labels(self, position: int, problem):
        """The label image of a KITTI frame (H×W uint8, 255 = none), or None when it has none."""
        if self.spec.kind != "kitti" or problem.superpixels is None:
            return None
        labels = getattr(self._source(), "pixel_labels", None)
        return None if labels is None else labels(position, problem.superpixels.shape)

    def _source(self):
        if self._opened is None:
            self._opened = open_source(self.frames_spec)
        return self._opened

    def frame(self, position: int):
        """The Frame (image, scan, calibration, labels) behind the problem at `position`, or None when unknown.

        Simulated frames are rendered again (seconds each); real ones are read from disk.
        """
        return None if self.frames_spec is None else self._source().frame(position)
