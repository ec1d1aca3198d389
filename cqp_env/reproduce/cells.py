"""What both chapters' tables are made of: the macro metrics and the six classes reported, a figure over worlds
as its mean and Student-t 95 % half-width (an entry, kept beside its per-world values) and as a Markdown cell,
printed from those values by the one formatter."""
from __future__ import annotations

import numpy as np

from cqp_env.core.classes import CLASS_NAMES, UNKNOWN
from cqp_env.core.metrics import format_interval, student_interval

MACRO = {"precision": "macro_precision", "recall": "macro_recall", "accuracy": "macro_accuracy", "f1": "macro_f1"}
TABLE_CLASSES = tuple(name for k, name in enumerate(CLASS_NAMES) if k != UNKNOWN)


def interval_entry(values) -> tuple:
    """(mean, half-width) over the finite values; (None, None) when there are none."""
    finite = [v for v in values if v is not None and np.isfinite(v)]
    return student_interval(finite) if finite else (None, None)


def plain(values) -> list:
    """Values as JSON keeps them: floats, None where undefined."""
    return [float(v) if v is not None and np.isfinite(v) else None for v in values]


def cell(values, digits: int = 3, signed: bool = False) -> str:
    """A Markdown cell of a figure's per-world values (None where undefined) as `format_interval` prints them:
    '0.612 ± 0.030' from three values on, the values themselves below ('0.600, 0.624'), '—' when none is finite."""
    return format_interval([] if values is None else values, digits, signed)
