"""Change detectors on a scalar stream (e.g. the loss), with River's interface: `update(x)`, `drift_detected`.

>>> import random
>>> from learners.detectors import ADWIN, PageHinkley
>>> rng = random.Random(12345)
>>> stream = rng.choices([0, 1], k=1000) + rng.choices(range(4, 8), k=1000)
>>> ph, adwin = PageHinkley(), ADWIN()
>>> [i for i, x in enumerate(stream) if ph.update(x).drift_detected]
[1006]
>>> [i for i, x in enumerate(stream) if adwin.update(x).drift_detected]
[1023]
"""
from __future__ import annotations

from learners.detectors.adwin import ADWIN
from learners.detectors.base import DriftDetector
from learners.detectors.page_hinkley import PageHinkley
from learners.spec import parse_spec

__all__ = ["ADWIN", "DETECTORS", "DriftDetector", "PageHinkley", "make_detector"]

DETECTORS = {cls.name: cls for cls in (PageHinkley, ADWIN)}


def make_detector(spec: str) -> DriftDetector:
    """A detector from a spec such as ``"adwin:delta=0.01"`` or ``"page-hinkley:threshold=5"``."""
    name, hyper = parse_spec(spec)
    key = name.lower().replace("_", "-")
    if key not in DETECTORS:
        raise KeyError(f"unknown detector {name!r}; available: {', '.join(sorted(DETECTORS))}")
    return DETECTORS[key](**hyper)
