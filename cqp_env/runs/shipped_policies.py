"""User policies (`--import`) sent to Ray workers as their source: a policy file, or a module name that is one file,
travels with the task and is written into a folder of the node cache named by its digest, and imported from there;
its bytes, hence the source digest in the run key, are the driver's. A package module name is imported as named (it
must be installed on every node)."""
from __future__ import annotations

import hashlib
import importlib.util
from pathlib import Path

import learners
from cqp_env.core.storage import write_text_atomic


def ship(imports) -> tuple:
    """((file name or None, module name or path, source text or None), …) of resolved `--import` items."""
    shipped = []
    for item in imports:
        path = Path(item) if item.endswith(".py") else _single_file(item)
        if path is None:
            shipped.append((None, item, None))
        else:
            shipped.append((path.name, item, path.read_text()))
    return tuple(shipped)


def _single_file(name: str) -> Path | None:
    """The file of a top-level module that is one .py file, else None (a package, a dotted or a missing name)."""
    if "." in name:
        return None
    spec = importlib.util.find_spec(name)
    if spec is None or spec.submodule_search_locations is not None or not str(spec.origin).endswith(".py"):
        return None
    return Path(spec.origin)


def install(shipped, cache) -> list:
    """Write the shipped sources under `cache`/policies/<digest>/ and import every policy; returns what was imported."""
    items = []
    for name, item, source in shipped:
        if source is None:
            items.append(item)
            continue
        digest = hashlib.sha256(source.encode()).hexdigest()[:16]
        target = Path(cache) / "policies" / digest / name
        if not target.is_file():
            write_text_atomic(target, source)
        items.append(str(target))
    return learners.import_policies(items)
