"""Frame segments of a scenario as CRF problems: `prepared:` folders are read, `synthetic:` and `kitti:`
sources are run through the perception pipeline once and cached (cqp_env.perception.cache).

Metrics are computed on pixels for KITTI raw drives that carry label images (`semantic/`, as simulated
drives written by `cqp-env synth` do); otherwise on the superpixels' majority ground truth weighted by
size (FrameProblem.gt, FrameProblem.size).
"""
from __future__ import annotations

from pathlib import Path

from cqp_env.perception.cache import load_prepared, prepare_source
from cqp_env.core.problem import FrameProblem
from cqp_env.sources.kitti import RawDrive, read_label_image
from cqp_env.sources.spec import SourceSpec, open_source


class SourceProblems:
    """The first `frames` CRF problems of one source spec, loaded from the perception cache on access."""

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
            # frames and seed of the simulated world come from the scenario segment, other options from the spec
            frames_spec = spec.with_options(frames=int(frames), seed=int(seed)) if spec.kind == "synthetic" else spec
            self.frames_spec = str(frames_spec)
            frames = min(int(frames), len(open_source(frames_spec)))  # a drive may be shorter than asked
            # the parsed spec, not its text, so that a simulated profile read with the scenario is not read again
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
        problem = FrameProblem.load(self.paths[position]) if self.paths is not None else self._problems[position]
        return problem, self._pixel_labels(position, problem)

    def _pixel_labels(self, position: int, problem):
        """The label image of a KITTI raw drive frame (H×W uint8, 255 = none), or None when it has none."""
        if self.spec.kind != "kitti" or problem.superpixels is None:
            return None
        source = self._source()
        if not isinstance(source, RawDrive):
            return None
        path = source.file("semantic", position, ".png")
        return read_label_image(path, problem.superpixels.shape) if path.exists() else None

    def _source(self):
        if self._opened is None:
            self._opened = open_source(self.frames_spec)
        return self._opened

    def frame(self, position: int):
        """The Frame (image, scan, calibration, labels) behind the problem at `position`, or None when unknown.

        Simulated frames are rendered again (seconds each); real ones are read from disk.
        """
        return None if self.frames_spec is None else self._source().frame(position)
