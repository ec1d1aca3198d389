"""What both chapters' tables are made of: the macro metrics and the six classes reported, and a figure over
worlds as its mean and Student-t 95 % half-width (an entry) and as a Markdown cell."""
from __future__ import annotations

import numpy as np

from cqp_env.core.classes import CLASS_NAMES, UNKNOWN
from cqp_env.core.metrics import format_mean_half, student_interval

MACRO = {"precision": "macro_precision", "recall": "macro_recall", "accuracy": "macro_accuracy", "f1": "macro_f1"}
TABLE_CLASSES = tuple(name for k, name in enumerate(CLASS_NAMES) if k != UNKNOWN)


def interval_entry(values) -> tuple:
    """(mean, half-width) over the finite values; (None, None) when there are none."""
    finite = [v for v in values if np.isfinite(v)]
    return student_interval(finite) if finite else (None, None)


def cell(mean, half) -> str:
    """'0.612 ± 0.030' (a stored mean and 95 % t half-width, as `format_interval` prints them), or '—'."""
    return format_mean_half(mean, half)
