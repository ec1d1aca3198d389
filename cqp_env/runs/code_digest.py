"""A digest of the code and models a run computes with: the .py files of `cqp_env/` and `learners/` and the model
files of `cqp_env/perception/models/`. A remote task carries the driver's and compares it with its node's, so a
node with other code or models fails with both digests named instead of giving silently different numbers."""
from __future__ import annotations

import functools
import hashlib
from pathlib import Path

import learners

PACKAGE = Path(__file__).resolve().parents[1]
MODELS = PACKAGE / "perception" / "models"


class CodeMismatch(RuntimeError):
    """A node runs other code or models than the driver."""


def code_files() -> list:
    """(name, path) of every file the digest covers, sorted; names are relative to the folder holding the packages,
    so that the digest does not depend on where they are installed."""
    learners_dir = Path(learners.__file__).resolve().parent
    files = [(root, path) for root in (PACKAGE, learners_dir) for path in root.rglob("*.py")]
    files += [(PACKAGE, path) for path in MODELS.rglob("*") if path.is_file()]
    return sorted((str(path.relative_to(root.parent)), path) for root, path in files if "__pycache__" not in path.parts)


@functools.lru_cache(maxsize=1)
def code_digest() -> str:
    """16 hex digits of every file of `code_files`, names and bytes (computed once per process)."""
    sha = hashlib.sha256()
    for name, path in code_files():
        sha.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
    return sha.hexdigest()[:16]


def check_code_digest(expected: str, where: str) -> None:
    """Raise CodeMismatch naming both digests when this process's code differs from `expected` (the driver's)."""
    here = code_digest()
    if here != expected:
        raise CodeMismatch(f"{where}: this node's cqp-env code and models (digest {here}, {PACKAGE}) differ from "
                           f"the driver's (digest {expected}); install the same commit and models on every node")
