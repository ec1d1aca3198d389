"""A table of either chapter as files: its JSON (NaN and infinities as null, which JSON lacks) and its Markdown,
each written atomically."""
from __future__ import annotations

import json
import math
from pathlib import Path

from cqp_env.core.storage import write_text_atomic


def json_safe(value):
    """`value` with every NaN or infinite float replaced by None (JSON has neither)."""
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_item(folder: Path, name: str, payload: dict | None = None, markdown: str | None = None):
    """Write `folder`/`name`.json from `payload` and `folder`/`name`.md from `markdown`, whichever is given."""
    if payload is not None:
        write_text_atomic(folder / f"{name}.json", json.dumps(json_safe(payload), indent=1, allow_nan=False))
    if markdown is not None:
        write_text_atomic(folder / f"{name}.md", markdown + "\n")
