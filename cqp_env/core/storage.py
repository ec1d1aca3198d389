"""Files that are never half-written or silently misread: atomic writes and checked, pickle-free `.npz` reads.

A write goes to a temp file in the target's folder, then os.replace, so no reader ever sees half a file;
leftovers of an interrupted write end in `.tmp`. Written files get the permissions a plain `open()` would
give them (mkstemp alone makes them 0600).
"""
from __future__ import annotations

import json
import os
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from tqdm import tqdm

TEMP_SUFFIX = ".tmp"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def atomic_open(path, mode: str = "wb"):
    """Open a temp file beside `path` for writing; on success it replaces `path`, on error it is removed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=TEMP_SUFFIX)
    try:
        with os.fdopen(fd, mode) as handle:
            yield handle
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_bytes_atomic(path, data: bytes) -> Path:
    """Write bytes to `path` atomically."""
    with atomic_open(path, "wb") as handle:
        handle.write(data)
    return Path(path)


def write_text_atomic(path, text: str) -> Path:
    """Write text to `path` atomically."""
    with atomic_open(path, "w") as handle:
        handle.write(text)
    return Path(path)


def save_npz(path, arrays) -> Path:
    """Write a dict of arrays as a compressed `.npz`, atomically."""
    with atomic_open(path) as handle:
        np.savez_compressed(handle, **arrays)
    return Path(path)


def load_npz(path, what, required=(), format_version=None, error=ValueError) -> dict:
    """Every array of a `.npz`, read without pickle; raises `error` naming the file, `what` it should be, and the field."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            contents = {key: data[key] for key in data.files}
    except FileNotFoundError:
        raise
    except Exception as cause:  # truncated, bad CRC, not an npz, pickled objects
        raise error(f"{path}: not a readable {what} file ({cause})") from cause
    for key in required:
        if key not in contents:
            raise error(f"{path}: field '{key}' is missing (not a {what} file?)")
    if format_version is not None:
        found = int(contents.get("format_version", -1))
        if found != format_version:
            raise error(f"{path}: format_version is {found}, expected {format_version}")
    return contents


def set_aside(paths, folder, reason: str, then: str = "it is redone") -> None:
    """Move the files that exist among `paths` into `folder` (never overwriting: a taken name gets .1, .2, …)
    and say why on stderr, above any progress bar; a stale or unreadable result is kept, never deleted."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for path in map(Path, paths):
        if path.exists():
            target, suffix = folder / path.name, 1
            while target.exists():
                target = folder / f"{path.stem}.{suffix}{path.suffix}"
                suffix += 1
            os.replace(path, target)
    tqdm.write(f"{reason}: set aside in {folder}, {then}", file=sys.stderr)


def keyed_result(path, digest: str, companions=(), then: str = "it is redone") -> dict | None:
    """The JSON object at `path` when its "key" is `digest`, else None (also when there is none). An unreadable
    one is set aside in corrupt/, one of another key (what made it changed since) in superseded/<its key>/,
    with its `companions` (a run's CSV) and a message naming it; nothing is deleted."""
    path = Path(path)
    if not path.exists():
        return None
    try:
        result = json.loads(path.read_text())
        if not isinstance(result, dict):
            raise ValueError(f"a JSON {type(result).__name__}, not an object")
    except (ValueError, UnicodeDecodeError) as error:
        set_aside((path, *companions), path.parent / "corrupt", f"{path}: unreadable result ({error})", then)
        return None
    if result.get("key") != digest:
        old = result.get("key") or "unkeyed"
        set_aside((path, *companions), path.parent / "superseded" / old,
                  f"{path}: result of another setting (key {old}, now {digest})", then)
        return None
    return result

