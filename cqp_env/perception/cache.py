"""The prepared-frame cache: one FrameProblem `.npz` per frame under OUT/<key>/, key = hash of source, settings and models.

A changed setting, model file or source gives a new key, so a stale cache is never reused. Files are
written atomically, an interrupted run resumes with the frames still missing, and a corrupt or
truncated file (FrameProblem.load raises ProblemError) or one built for another frame is rebuilt.
A process decodes each frame file once while it is unchanged (`read_problem`, bounded by
PROBLEM_MEMORY_BYTES): several runs on one world in one process share the decoded frames.
"""
from __future__ import annotations

import copy
import hashlib
import json
import os
import time
import warnings
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import fields
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from cqp_env.perception.pipeline import (
    PIPELINE_VERSION,
    PerceptionModels,
    PerceptionSettings,
    prepare_frame,
)
from cqp_env.core.problem import FrameProblem, ProblemError
from cqp_env.sources.spec import SourceSpec, open_source
from cqp_env.core.storage import TEMP_SUFFIX, write_text_atomic
from cqp_env.core.workers import ignore_interrupts
# torch is imported inside the worker set-up: it takes seconds to load and `cqp-env --help` must not pay for it

MANIFEST = "manifest.json"
FRAME_FILE = "frame_{:06d}.npz"
STALE_SECONDS = 600  # a temporary file this old belongs to an interrupted run
PROBLEM_MEMORY_BYTES = 768 * 2**20  # decoded frames kept per process (~2 MB each at 1242×375: ~380 frames)
_DECODED = OrderedDict()  # (path, inode, size, mtime) -> FrameProblem with read-only arrays, least recent first


def read_problem(path) -> FrameProblem:
    """The FrameProblem of a frame file, decoded once per process while the file is unchanged (same inode,
    size and modification time; least recently read frames are dropped beyond PROBLEM_MEMORY_BYTES).

    Every caller gets its own FrameProblem and meta dict over shared arrays, which are read-only: a change to
    one would otherwise show in every later run of the process.
    """
    path = Path(path)
    status = path.stat()
    key = (str(path.resolve()), status.st_ino, status.st_size, status.st_mtime_ns)
    problem = _DECODED.get(key)
    if problem is None:
        problem = FrameProblem.load(path)
        for array in (getattr(problem, f.name) for f in fields(problem)):
            if isinstance(array, np.ndarray):
                array.setflags(write=False)
        _DECODED[key] = problem
        while len(_DECODED) > 1 and sum(map(_decoded_bytes, _DECODED.values())) > PROBLEM_MEMORY_BYTES:
            _DECODED.popitem(last=False)
    else:
        _DECODED.move_to_end(key)
    own = copy.copy(problem)
    own.meta = copy.deepcopy(problem.meta)
    return own


def _decoded_bytes(problem: FrameProblem) -> int:
    return sum(array.nbytes for array in (getattr(problem, f.name) for f in fields(problem)) if isinstance(array, np.ndarray))


def cache_key(identity: str, settings: PerceptionSettings, models_digest: str) -> str:
    """16-hex-digit key of a prepared source: its identity, the settings hash and the model files' digest."""
    text = json.dumps({"source": identity, "settings": settings.hash, "models": models_digest,
                       "pipeline": PIPELINE_VERSION}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def frame_path(directory, position: int) -> Path:
    """Cache file of the frame at `position` in the source."""
    return Path(directory) / FRAME_FILE.format(position)


def cached_problem(path: Path, position: int, settings_hash: str):
    """The cached problem at `path` if it is complete and was built for this frame and settings, else None."""
    if not path.is_file():
        return None
    try:
        problem = read_problem(path)
    except ProblemError as error:
        warnings.warn(f"{path}: unusable cache file, rebuilding it ({error})", stacklevel=3)
        return None
    if problem.meta.get("position") != position or problem.meta.get("settings_hash") != settings_hash:
        warnings.warn(f"{path}: cache file was built for another frame or settings, rebuilding it", stacklevel=3)
        return None
    return problem


def _write_json(path: Path, value: dict):
    """Write JSON atomically."""
    write_text_atomic(path, json.dumps(value, indent=2, sort_keys=True))


def _read_manifest(directory: Path) -> dict:
    path = directory / MANIFEST
    try:
        manifest = json.loads(path.read_text())
        manifest["frames"] = int(manifest["frames"])
    except (ValueError, KeyError, TypeError) as error:
        raise ProblemError(f"{path}: not a valid manifest ({error!r})") from None
    return manifest


# one source and one set of models per worker process, opened by the pool's initializer
_WORKER = {}


def opened_source(spec):
    """A source spec (str, path or SourceSpec) opened with `open_source`; an object with len(), frame(i) and
    identity as is."""
    return open_source(spec) if isinstance(spec, (str, os.PathLike, SourceSpec)) else spec


def _start_worker(spec, settings_values, plda_path, fcn_path, model_set, threads):
    ignore_interrupts()
    import torch

    if threads:
        torch.set_num_threads(threads)
    _WORKER.update(source=opened_source(spec), settings=PerceptionSettings(**settings_values),
                   models=PerceptionModels.load(plda_path, fcn_path, model_set=model_set))


def _prepare_one(position: int, path: str, source_identity: str) -> str:
    frame = _WORKER["source"].frame(position)
    problem = prepare_frame(frame, _WORKER["settings"], _WORKER["models"])
    problem.meta.update(position=position, source=source_identity)
    problem.save(path)
    return path


def source_model_set(source) -> str:
    """The shipped model set a source's frames get by default: its `provenance` ("real" or "simulated"; a source
    object that does not say is taken as simulated)."""
    return getattr(source, "provenance", "simulated")


def remove_stale_temporaries(directory: Path) -> None:
    """Remove the temporary files an interrupted write left in `directory` (older than STALE_SECONDS); a temporary
    file that another process renames or removes meanwhile (its write finishing) is not an error."""
    for stale in directory.glob("*" + TEMP_SUFFIX):
        try:
            if time.time() - stale.stat().st_mtime > STALE_SECONDS:
                stale.unlink(missing_ok=True)
        except FileNotFoundError:
            continue


def source_name(source) -> str:
    """A short human name of an opened source for progress bars: its `name`, its drive, or its folder."""
    for attribute in ("name", "drive", "path"):
        value = getattr(source, attribute, None)
        if value is not None:
            return str(value)
    return type(source).__name__


def prepare_source(spec, out_dir, frames: int | None = None, settings: PerceptionSettings | None = None,
                   plda_path=None, fcn_path=None, workers: int = 2, progress: bool = True,
                   model_set: str | None = None) -> list[Path]:
    """Prepare the first `frames` frames (default: all) of a source into OUT/<key>/; returns the frame files.

    `spec` is a source spec or an opened source. Frames already cached and valid are reused; the rest
    are built in `workers` processes. The classifiers are shipped `model_set` ("simulated" or "real"; default:
    the source's provenance), or the files given; the manifest and every problem's meta["models"] record them.
    """
    settings = settings or PerceptionSettings()
    if int(workers) < 1:
        raise ValueError(f"prepare_source: workers must be ≥ 1, got {workers!r}")
    source = opened_source(spec)
    total = len(source) if frames is None else int(frames)
    if not 1 <= total <= len(source):
        raise ValueError(f"prepare_source: frames must lie in 1..{len(source)} for source {spec!r}, got {frames!r}")
    model_set = model_set or source_model_set(source)
    models = PerceptionModels.load(plda_path, fcn_path, model_set=model_set)  # fails early on missing models
    directory = Path(out_dir) / cache_key(source.identity, settings, models.digest)
    directory.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(directory)
    paths = [frame_path(directory, i) for i in range(total)]
    missing = [i for i, path in enumerate(paths) if cached_problem(path, i, settings.hash) is None]
    name = spec if isinstance(spec, str) else source_name(source)
    bar = tqdm(total=total, initial=total - len(missing), desc=f"prepare {name}", unit="frame",
               disable=not progress or not missing)  # no bar for frames already cached
    initargs = (spec, settings.to_dict(), plda_path, fcn_path, model_set, 1 if workers > 1 else 0)
    if workers == 1 or len(missing) <= 1:
        _WORKER.update(source=source, settings=settings, models=models)
        for i in missing:
            _prepare_one(i, str(paths[i]), source.identity)
            bar.update()
    else:
        pool = ProcessPoolExecutor(max_workers=min(workers, len(missing)), initializer=_start_worker, initargs=initargs)
        try:
            futures = [pool.submit(_prepare_one, i, str(paths[i]), source.identity) for i in missing]
            for future in as_completed(futures):
                future.result()
                bar.update()
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
    bar.close()
    # the manifest is written last, so it only ever lists frames that are all on disk
    previous = _read_manifest(directory) if (directory / MANIFEST).is_file() else {}
    spec_text = str(spec) if isinstance(spec, (str, os.PathLike, SourceSpec)) else source.identity
    _write_json(directory / MANIFEST, {"source": source.identity, "spec": spec_text,
                                       "frames": max(total, int(previous.get("frames", 0))),
                                       "settings": settings.to_dict(), "settings_hash": settings.hash,
                                       "models_digest": models.digest, "models": models.record,
                                       "has_scans": bool(getattr(source, "has_scans", True)),
                                       "pipeline": PIPELINE_VERSION})
    return paths


class PreparedSource(Sequence):
    """The frames of one prepared cache directory, loaded (and validated) on access.

    >>> prepared = load_prepared("cache/3f2a9c0d1e4b5a6f")   # doctest: +SKIP
    >>> len(prepared), prepared[0].m                         # doctest: +SKIP
    (20, 1587)
    """

    def __init__(self, directory: Path, manifest: dict, paths: list[Path]):
        self.directory, self.manifest, self.paths = directory, manifest, paths

    @property
    def identity(self) -> str:
        return f"prepared:{self.directory.resolve()}"

    def __len__(self) -> int:
        return len(self.paths)

    def __getitem__(self, index):
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(len(self)))]
        return read_problem(self.paths[index])


def load_prepared(directory) -> PreparedSource:
    """Open a directory written by `prepare_source`: the keyed folder, or an output folder holding exactly one.

    Every frame file the manifest lists must exist; errors name the folder and what is missing.
    """
    directory = Path(directory)
    if not (directory / MANIFEST).is_file():
        keyed = sorted(p.parent for p in directory.glob(f"*/{MANIFEST}"))
        if len(keyed) != 1:
            found = ", ".join(p.name for p in keyed) or "none"
            raise FileNotFoundError(f"{directory}: expected a prepared folder with {MANIFEST} "
                                    f"(or exactly one such sub-folder; found {found})")
        directory = keyed[0]
    manifest = _read_manifest(directory)
    total = manifest["frames"]
    paths = [frame_path(directory, i) for i in range(total)]
    absent = [p.name for p in paths if not p.is_file()]
    if absent:
        raise FileNotFoundError(f"{directory}: {len(absent)} of {total} frame files missing (first: {absent[0]}); "
                                f"run `cqp-env prepare {manifest.get('spec', 'SOURCE')}` again to finish it")
    return PreparedSource(directory, manifest, paths)
