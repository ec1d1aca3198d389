"""Chapter 3's inputs: the drive stand-ins on world seeds of one range, prepared through the perception cache,
with pLDA posteriors as the only unaries (Chapter 3 has no FCN fusion; Eq. 4.1 belongs to Chapter 4)."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from cqp_env.scenarios import RANGE_RUN_SEEDS, range_world_seed
from cqp_env.online.source_problems import SourceProblems

TEST_DRIVES = ("0093", "0095", "0021", "0059", "0043")  # §3.4's validation drives
TRAINING_DRIVES = ("0048", "0091", "0106")  # §3.4's training drives: the weight grid search only
UNARIES = ("pLDA posteriors only: FrameProblem.plda, which the perception pipeline stores beside the fused "
           "unary of Eq. 4.1, is used as the unary; no FCN votes")


@dataclass(frozen=True)
class World:
    """One world of one drive's stand-in: run seed k of a range gives world seed base + 10·k
    (docs/design.md "Choosing worlds", segment 0)."""

    drive: str
    split: str  # "training" or "evaluation"
    run_seed: int

    def __post_init__(self):
        if self.split not in ("training", "evaluation"):
            raise ValueError(f"world split must be 'training' or 'evaluation', got {self.split!r}")
        if not 0 <= int(self.run_seed) < RANGE_RUN_SEEDS:
            raise ValueError(f"run seed must lie in 0..{RANGE_RUN_SEEDS - 1} (one world range), got {self.run_seed!r}")

    @property
    def seed(self) -> int:
        """The world seed."""
        return range_world_seed(self.split, self.run_seed)

    @property
    def spec(self) -> str:
        """The source spec of the drive's simulated stand-in."""
        return f"synthetic:drive-{self.drive}"

    @property
    def name(self) -> str:
        """drive-XXXX/worldSSSS, the world's place in result folders."""
        return f"drive-{self.drive}/world{self.seed}"


@dataclass(frozen=True)
class WorldFrames:
    """The scored frames of a world: (position, pLDA-only problem, pixel labels or None) and the cache folder key."""

    frames: list
    cache_key: str


def plda_problem(problem):
    """The frame's CRF with its pLDA posteriors as the unary (a new problem: reductions are built from its unary)."""
    return dataclasses.replace(problem, unary=problem.plda)


def world_frames(world: World, length: int, every: int, cache_dir, progress: bool = False) -> WorldFrames:
    """Frames 0, every, 2·every, … of the first `length` of the world, prepared (or read) through the cache."""
    if every < 1 or length < 1:
        raise ValueError(f"world frames: length and every must be ≥ 1, got {length} and {every}")
    source = SourceProblems(world.spec, length, seed=world.seed, cache_dir=cache_dir, progress=progress)
    frames = []
    for position in range(0, source.frames, every):
        problem, pixels = source.load(position)
        frames.append((position, plda_problem(problem), pixels))
    return WorldFrames(frames=frames, cache_key=source.paths[0].parent.name)
