"""The frames the world-versus-KITTI instrument measures, prepared by the perception pipeline with a chosen pLDA:
simulated stand-ins on calibration worlds, and real labelled frames split by KITTI sequence for a
leave-one-sequence-out pLDA (fit on the other sequences, score the held-out one).
"""
from __future__ import annotations

import hashlib
from pathlib import Path

from cqp_env.core.problem import FrameProblem
from cqp_env.perception.cache import prepare_source, source_name

# perception.training is imported inside fit_plda: it loads torch, which the instrument's other parts never need


class FramePositions:
    """The frames of an opened source at chosen positions, itself a source (len, frame, identity), so that the
    perception cache prepares only those."""

    def __init__(self, source, positions):
        self.source, self.positions = source, [int(p) for p in positions]
        self.provenance = getattr(source, "provenance", "simulated")  # which shipped models its frames get
        bad = [p for p in self.positions if not 0 <= p < len(source)]
        if bad:
            raise ValueError(f"{source.identity}: frame positions {bad} outside 0..{len(source) - 1}")

    @property
    def name(self) -> str:
        """The source's name and the positions, for progress bars."""
        return f"{source_name(self.source)} frames {','.join(map(str, self.positions))}"

    @property
    def identity(self) -> str:
        return f"{self.source.identity}@{','.join(map(str, self.positions))}"

    def __len__(self) -> int:
        return len(self.positions)

    def __iter__(self):
        return (self.frame(i) for i in range(len(self)))

    def frame(self, index: int):
        return self.source.frame(self.positions[index])


def prepared_problems(source, cache_dir, plda_path=None, progress: bool = True) -> list:
    """Every frame of an opened `source` as a FrameProblem, prepared (or read) through the perception cache with
    the pLDA at `plda_path` (default: the shipped one for the source's provenance); one process, the machine is
    shared."""

    paths = prepare_source(source, Path(cache_dir) / "prepared", plda_path=plda_path, workers=1, progress=progress)
    return [FrameProblem.load(path) for path in paths]


def frame_names(source) -> list:
    """The names of a source's frames: a labelled folder's file names, else drive_index of each frame."""
    names = getattr(source, "names", None)
    if names is not None:
        return list(names)
    return [f"{frame.drive}_{int(frame.index):06d}" for frame in source]


def sequence_of(name: str) -> str:
    """The KITTI odometry sequence of a frame name `SS_FFFFFF` (the Zagreb set's naming): `SS`."""
    sequence, sep, _ = str(name).partition("_")
    if not sep or not sequence.isdigit():
        raise ValueError(f"frame name {name!r} is not SS_FFFFFF: cannot tell its sequence for the split")
    return sequence


def sequence_folds(source) -> dict:
    """{held-out sequence: (positions of the other sequences, positions of that sequence)} of a labelled source."""
    sequences = [sequence_of(name) for name in frame_names(source)]
    if len(set(sequences)) < 2:
        raise ValueError(f"{source.identity}: leave-one-sequence-out needs two or more sequences, got {sorted(set(sequences))}")
    return {s: ([i for i, t in enumerate(sequences) if t != s], [i for i, t in enumerate(sequences) if t == s])
            for s in sorted(set(sequences))}


def fit_plda(sources, out_dir, progress: bool = True) -> Path:
    """Fit pLDA (Table 3.1 features, as `cqp-env train`) on every frame of the opened `sources` (e.g.
    FramePositions); the model file, reused when it exists (its name is a digest of the frames' identities)."""
    from cqp_env.perception.training import FrameSelection, train_plda

    identity = "+".join(source.identity for source in sources)
    path = Path(out_dir) / f"plda-{hashlib.sha256(identity.encode()).hexdigest()[:16]}.npz"
    if not path.is_file():
        model, _, _ = train_plda(FrameSelection(sources), cache_dir=Path(out_dir) / "samples", progress=progress)
        model.save(path)
    return path
