"""YAML read with the line of every node, so that a scenario's errors name its file, line and key path."""
from __future__ import annotations

import math
from pathlib import Path

import yaml

from cqp_env.scenarios.model import ScenarioError


class Reader:
    """Walks a loaded YAML document with its node marks, so that errors can name file, line and key path."""

    def __init__(self, origin: str, marks: dict):
        self.origin, self.marks = origin, marks

    def fail(self, path: tuple, message: str, value=None):
        line = self.marks.get(path)
        where = f"{self.origin}:{line}" if line else self.origin
        key = key_path(path) or "<top>"
        shown = "" if value is None else f" (got {value!r})"
        raise ScenarioError(f"{where}: {key}: {message}{shown}")

    def mapping(self, value, path, allowed: set, required: set = frozenset()):
        if not isinstance(value, dict):
            self.fail(path, "must be a mapping", value)
        for key in value:
            if not isinstance(key, str):
                self.fail(path, "keys must be strings", key)
            if key not in allowed:
                self.fail(path + (key,), f"unknown key; allowed: {', '.join(sorted(allowed))}", key)
        for key in sorted(required):
            if key not in value:
                self.fail(path, f"missing required key '{key}'")
        return value

    def integer(self, value, path, minimum=None):
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(path, "must be an integer", value)
        if minimum is not None and value < minimum:
            self.fail(path, f"must be ≥ {minimum}", value)
        return value

    def number(self, value, path, positive=False):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.fail(path, "must be a finite number", value)
        if positive and value <= 0:
            self.fail(path, "must be > 0", value)
        return float(value)

    def string(self, value, path):
        if not isinstance(value, str) or not value.strip():
            self.fail(path, "must be a non-empty string", value)
        return value

    def string_list(self, value, path):
        if not isinstance(value, list) or not value:
            self.fail(path, "must be a non-empty list", value)
        return [self.string(v, path + (i,)) for i, v in enumerate(value)]


def read_marked(path: Path):
    """(data, Reader) of a YAML file, read with SafeLoader only; an unreadable file, bad YAML, a duplicate key or
    an empty file is a ScenarioError naming the file (and the line)."""
    try:
        text = path.read_text()
    except OSError as error:
        raise ScenarioError(f"{path}: cannot read scenario file ({error.strerror})") from None
    loader = yaml.SafeLoader(text)  # one parse: the node tree gives the lines, the same tree gives the data
    try:
        node = loader.get_single_node()
        data = None if node is None else loader.construct_document(node)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f"{path}:{mark.line + 1}" if mark else str(path)
        raise ScenarioError(f"{where}: not valid YAML ({getattr(error, 'problem', error)})") from None
    finally:
        loader.dispose()
    marks = {}
    reader = Reader(str(path), marks)
    _collect_marks(node, (), marks, reader)
    if data is None:
        reader.fail((), "the file is empty")
    return data, reader


def _collect_marks(node, path, marks, reader):
    """Record the line of every node by key path; reject duplicate keys (PyYAML would keep the last silently)."""
    if node is None:
        return
    marks[path] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        seen = set()
        for key_node, value_node in node.value:
            key = key_node.value
            if key in seen:
                marks[path + (key,)] = key_node.start_mark.line + 1
                reader.fail(path + (key,), "duplicate key", key)
            seen.add(key)
            _collect_marks(value_node, path + (key,), marks, reader)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _collect_marks(item, path + (i,), marks, reader)


def key_path(path) -> str:
    """('segments', 0, 'source') -> 'segments[0].source'."""
    text = ""
    for part in path:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else part)
    return text
