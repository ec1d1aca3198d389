"""Loading a user's policy module by name or file, so that `--import` makes its registered learners available in a
command and in every worker process, and the digest of a learner's source file, so that an edited policy's runs
are redone rather than reused."""
from __future__ import annotations

import hashlib
import importlib
import inspect
import marshal
import sys
from pathlib import Path
from types import ModuleType

SHIPPED = Path(__file__).resolve().parent


def resolve_import(item: str) -> str:
    """What a worker imports for `--import ITEM`: an existing .py file as its absolute path (a worker may run in
    another folder), anything else as the module name given. A missing file is a ValueError naming it."""
    path = Path(item).expanduser()
    if item.endswith(".py") or path.is_file():
        if not path.is_file():
            raise ValueError(f"--import {item}: no such file")
        return str(path.resolve())
    return item


def import_policy(item: str) -> ModuleType:
    """Import a policy module (its `@learners.register` classes register themselves): a .py file by path (its
    folder goes on sys.path and it is imported under its file name, as `import my_policy` beside it would), or a
    module name importable from the working directory or sys.path. Importing it again is free."""
    target = resolve_import(item)
    if target.endswith(".py"):
        folder, name = str(Path(target).parent), Path(target).stem
        if folder not in sys.path:
            sys.path.insert(0, folder)
    else:
        name = target
        if "" not in sys.path and str(Path.cwd()) not in sys.path:
            sys.path.insert(0, str(Path.cwd()))
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as error:
        if error.name != name.split(".")[0]:
            raise  # the policy itself imports something missing: its own traceback says what
        raise ValueError(f"--import {item}: no module named {name!r} and no such file") from None


def import_policies(items) -> list:
    """`import_policy` of each item, in order; the resolved items (what a worker needs) are returned."""
    resolved = [resolve_import(item) for item in items]
    for item in items:
        import_policy(item)
    return resolved


def source_digest(learner) -> str | None:
    """16 hex digits of the source files that define a learner's class and the classes of the learners it wraps
    (`partial`'s inner one), for those from outside this package (a user's policy), else None: the shipped
    learners are versioned with the package. A class with no source file (defined in a notebook or by exec) is
    digested by its methods' compiled code instead, so that it too is redone when edited."""
    parts = dict(part for cls in _learner_classes(learner) if (part := _class_source(cls)) is not None)
    if not parts:
        return None
    return hashlib.sha256(b"".join(parts[key] for key in sorted(parts))).hexdigest()[:16]


def _class_source(cls) -> tuple[str, bytes] | None:
    """Where a class is defined and the bytes that version it: None for a shipped one, else its source file's
    path and bytes, else its qualified name and its methods' compiled code."""
    try:
        path = inspect.getsourcefile(cls)
    except (OSError, TypeError):  # no file: a module that is not imported (exec) or an interactive __main__
        path = None
    if path and Path(path).is_file():
        return None if Path(path).resolve().is_relative_to(SHIPPED) else (path, Path(path).read_bytes())
    return f"{cls.__module__}.{cls.__qualname__}", b"".join(marshal.dumps(value.__code__) for value in vars(cls).values() if inspect.isfunction(value))


def _learner_classes(learner) -> list:
    """The learner's class and, through its attributes, those of the learners it holds."""
    held = [value for value in vars(learner).values() if hasattr(value, "step") and hasattr(value, "hyper")]
    return [type(learner)] + [cls for inner in held for cls in _learner_classes(inner)]
