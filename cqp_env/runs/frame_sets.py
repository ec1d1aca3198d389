"""Prepared frames as values that travel between nodes that share no folder: a frame set is one source's first frames
in one world, prepared on a worker into its node cache and returned as file bytes, written into the driver's frames
cache by the driver, and sent to the runs that read it as one object (its superpixel maps left out where no pixel is
scored), which a worker writes into its own node cache, keyed as the driver's.

Files are named relative to a frames cache (`prepared/<key>/frame_000000.npz`), so that a node cache and the
driver's cache hold them at the same places.
"""
from __future__ import annotations

import dataclasses
import functools
import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from cqp_env.core.problem import FrameProblem
from cqp_env.core.storage import write_bytes_atomic
from cqp_env.online.scenario_frames import ScenarioFrames
from cqp_env.online.source_problems import source_frames_spec
from cqp_env.perception.cache import MANIFEST, cache_key, cached_problem, frame_path, prepare_source, source_model_set
from cqp_env.perception.pipeline import PerceptionSettings, model_paths, models_digest
from cqp_env.sources.spec import SourceSpec, open_source
# ray is imported inside `node_cache`: it takes seconds to load and `cqp-env --help` must not pay for it

PREPARED = "prepared"  # the folder of prepared sources under a frames cache (as SourceProblems prepares them)


@dataclass(frozen=True)
class FrameSet:
    """The first `frames` prepared problems of source `spec` in world `seed` (a key of ScenarioFrames.source_frames)."""

    spec: SourceSpec
    seed: int
    frames: int

    @property
    def label(self) -> str:
        return f"{self.spec} world {self.seed}"


def world_frame_sets(scenario, run_seed: int) -> list:
    """The frame sets the worlds of `run_seed` read (none for random problems); prepared: folders are read in place."""
    return _frame_sets(ScenarioFrames(scenario, run_seed=run_seed), range(len(scenario.segments)))


def segment_frame_sets(scenario, run_seed: int, k: int) -> list:
    """The frame sets segment k of the worlds of `run_seed` reads: its own, the previous segment's when it blends
    in from it, and the first segment's, whose first frame a stream's reset reads."""
    segments = {0, k} | ({k - 1} if k > 0 and scenario.segments[k].blend else set())
    return _frame_sets(ScenarioFrames(scenario, run_seed=run_seed), sorted(segments))


def _frame_sets(frames: ScenarioFrames, segments) -> list:
    needs = frames.source_frames()
    keys = dict.fromkeys(frames.source_keys[k] for k in segments)
    return [FrameSet(key[0], int(key[1]), int(needs[key])) for key in keys
            if key is not None and key[0].kind != "prepared"]


@functools.lru_cache(maxsize=None)
def layout(frame_set: FrameSet) -> tuple:
    """(folder relative to a frames cache, frame count, whether runs need the superpixel maps) of a frame set: the
    folder `prepare_source` writes it into, and the maps where a KITTI source has label images to score pixels on."""
    spec = source_frames_spec(frame_set.spec, frame_set.frames, frame_set.seed)
    source = open_source(spec)
    digest = models_digest(model_paths(model_set=source_model_set(source)))
    folder = Path(PREPARED) / cache_key(source.identity, PerceptionSettings(), digest)
    pixels = spec.kind == "kitti" and getattr(source, "pixel_labels", None) is not None
    return folder, min(frame_set.frames, len(source)), pixels


def cached_files(frame_set: FrameSet, cache) -> list | None:
    """The frame files of a frame set in the frames cache `cache`, or None when one is missing or unusable."""
    folder, frames, _ = layout(frame_set)
    paths = [frame_path(Path(cache) / folder, i) for i in range(frames)]
    settings = PerceptionSettings().hash
    return paths if all(cached_problem(path, i, settings) is not None for i, path in enumerate(paths)) else None


def prepare_into(frame_set: FrameSet, cache) -> list:
    """Prepare a frame set into the frames cache `cache`, in this process; returns its frame files."""
    _, frames, _ = layout(frame_set)
    spec = source_frames_spec(frame_set.spec, frame_set.frames, frame_set.seed)
    return prepare_source(spec, Path(cache) / PREPARED, frames=frames, workers=1, progress=False)


def prepare_here(frame_set: FrameSet, cache) -> dict:
    """Prepare a frame set into the frames cache `cache` (one process) and return its files, {name: bytes}."""
    paths = prepare_into(frame_set, cache)
    return {str(path.relative_to(cache)): path.read_bytes() for path in [*paths, paths[0].parent / MANIFEST]}


def land_files(cache, files: dict) -> None:
    """Write prepared files into the driver's frames cache, atomically, frames before the manifest; a manifest that
    lists more frames than the one received is kept."""
    for name, data in sorted(files.items(), key=lambda item: item[0].endswith(MANIFEST)):
        target = Path(cache) / name
        if target.name == MANIFEST and target.is_file():
            if json.loads(target.read_text()).get("frames", 0) >= json.loads(data).get("frames", 0):
                continue
        write_bytes_atomic(target, data)


def run_payload(frame_set: FrameSet, paths) -> dict:
    """{name: bytes} a run of the frame set needs, from its files in the driver's cache: the frames, each without its
    superpixel map unless the run scores pixels."""
    folder, _, pixels = layout(frame_set)
    if pixels:
        return {str(folder / path.name): path.read_bytes() for path in paths}
    payload = {}
    with tempfile.TemporaryDirectory() as scratch:
        for path in paths:
            lean = Path(scratch) / path.name
            dataclasses.replace(FrameProblem.load(path), superpixels=None).save(lean)
            payload[str(folder / path.name)] = lean.read_bytes()
    return payload


def materialize(cache, payload: dict) -> None:
    """Write a run's frames into the node cache `cache` where they are not yet (atomically: tasks of one node share it)."""
    for name, data in payload.items():
        target = Path(cache) / name
        if not target.is_file():
            write_bytes_atomic(target, data)


def node_cache() -> Path:
    """The frames cache of the node this Ray worker runs on: its $CQP_ENV_CACHE, else cqp-env-cache under Ray's
    temp dir; never a folder of the driver's."""
    import ray

    given = os.environ.get("CQP_ENV_CACHE")
    return Path(given).expanduser() if given else Path(ray.get_runtime_context().get_temp_dir()) / "cqp-env-cache"
