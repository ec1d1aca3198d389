"""Independent random generators of a drive: every part of the world draws from its own generator keyed by
(seed, part, keys…), so any frame, chunk or conveyor block can be drawn alone and identically."""
from __future__ import annotations

import numpy as np

_PARTS = {"drive": 1, "district": 2, "chunk": 3, "traffic": 4, "people": 5, "noise": 6, "light": 7}


def generator(seed: int, part: str, *keys: int) -> np.random.Generator:
    """The generator of one part of the world (keys may be negative)."""
    return np.random.default_rng([seed, _PARTS[part], *[int(k) + 2 ** 40 for k in keys]])
