"""Learner and detector specs as typed on the command line: ``"name:key=value,key=value"``."""
from __future__ import annotations

import ast


def parse_spec(spec: str) -> tuple[str, dict]:
    """Split ``"name:k=v,k=v"`` into (name, hyperparameters); values are Python literals, else strings.

    Commas inside brackets or quotes belong to the value, so ``"adam:betas=(0.8,0.99)"`` and
    ``"drift-reset:detector='adwin:delta=0.01,clock=8'"`` work.
    """
    name, _, rest = str(spec).partition(":")
    if not name.strip():
        raise ValueError(f"learner spec {spec!r}: missing learner name before ':'")
    hyper = {}
    for item in _split_top_level(rest):
        key, eq, text = item.partition("=")
        key = key.strip()
        if not eq or not key.isidentifier():
            raise ValueError(f"learner spec {spec!r}: {item!r} is not of the form key=value")
        if key in hyper:
            raise ValueError(f"learner spec {spec!r}: hyperparameter {key!r} given twice")
        hyper[key] = _literal(text.strip())
    return name.strip(), hyper


def _split_top_level(text: str) -> list[str]:
    items, depth, start, quote = [], 0, 0, None
    for i, char in enumerate(text):
        if quote:
            quote = None if char == quote else quote
            continue
        quote = char if char in "'\"" else None
        depth += char in "([{"
        depth -= char in ")]}"
        if char == "," and depth == 0:
            items.append(text[start:i])
            start = i + 1
    items.append(text[start:])
    return [item for item in items if item.strip()]


def _literal(text: str):
    lowered = text.lower()
    if lowered in ("true", "false", "none"):
        return {"true": True, "false": False, "none": None}[lowered]
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text
