"""What both chapters' tables are made of: the macro metrics and the six classes reported, a figure over worlds
as its mean and Student-t 95 % half-width (an entry, kept beside its per-world values) and as a Markdown cell,
printed from those values by the one formatter; a paired difference of two learners' runs with its verdict."""
from __future__ import annotations

import numpy as np

from cqp_env.core.classes import CLASS_NAMES, UNKNOWN
from cqp_env.core.metrics import format_interval, student_interval
from cqp_env.core.paired import Decision, Pairing, decide, pair_runs

MACRO = {"precision": "macro_precision", "recall": "macro_recall", "accuracy": "macro_accuracy", "f1": "macro_f1"}
TABLE_CLASSES = tuple(name for k, name in enumerate(CLASS_NAMES) if k != UNKNOWN)
DELTA = 0.01  # one point of accuracy or F1: what the chapters' verdicts call equivalent (core.paired.decide's δ)
COMPARED = "compared"  # the summary field a paired value travels in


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


def paired_runs(a_runs, b_runs, value) -> Pairing:
    """b − a over the same worlds: two learners' runs ((summary, per-frame columns), as chapter4.runs.read_runs
    reads them) matched by run key (core.paired.pair_runs), `value(run)` the figure compared."""
    def summaries(runs):
        return [{**summary, COMPARED: float(value((summary, frames)))} for summary, frames in runs]

    return pair_runs(summaries(b_runs), summaries(a_runs), lambda summary: summary[COMPARED])


def finite_differences(pairing: Pairing):
    """A pairing's differences where both runs scored (NaN marks a figure a run could not score)."""
    d = pairing.differences
    return d[np.isfinite(d)]


def difference_entry(pairing: Pairing, decision: Decision | None = None) -> dict:
    """A paired difference as JSON keeps it: the mean and t half-width over worlds ("difference", "interval"),
    the per-world differences and their run seeds, and `decide`'s verdict at δ = 0.01 with the plain 95 % t
    interval ("low", "high"), n, the Wilcoxon p, the worlds δ needs and the runs left out. `decision`: one
    already made (e.g. under Holm over a family), else a single comparison."""
    d = finite_differences(pairing)
    decision = decision or decide(d, delta=DELTA)
    mean, half = interval_entry(d)
    return {"difference": mean, "interval": half, "per_seed": plain(pairing.differences),
            "run_seeds": [u["run_seed"] for u in pairing.units], **decision.as_dict(), "left_out": pairing.note()}


def decision_of(entry: dict) -> Decision:
    """The Decision a `difference_entry` was written from (for `core.paired.verdict_phrase`)."""
    return Decision(**{k: entry[k] for k in Decision.__dataclass_fields__})
