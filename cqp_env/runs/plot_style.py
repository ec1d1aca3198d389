"""The plots' conventions, shared by `cqp-env report` and `cqp-env reproduce`: Okabe & Ito's colour-blind-safe
palette with a fixed colour per learner, the mean over seeds or worlds with its Student-t 95 % band (each curve
itself below three), integer frame ticks, every switch marked, segments named over their frames, and the frame
from which `partial` keeps its Θ."""
from __future__ import annotations

import zlib

import numpy as np

from cqp_env.core.metrics import MIN_INTERVAL_VALUES, interval_label, student_interval
# matplotlib.ticker is imported inside `integer_ticks`: it is slow to load and the tables need none of it

# a learner keeps its colour in every plot (the palette: cqp_env/core/palette.py)
# the thesis's three baselines in three colours no colour-blind reader confuses: frozen blue, partial orange
FIXED_COLOURS = {"frozen": "#0072B2", "partial": "#E69F00", "adagrad": "#009E73", "adagrad-reset": "#D55E00"}
# every other shipped learner its own colour too (the rest of Okabe–Ito, then Tol's muted), so the leaderboard's
# eleven stay apart; a spec with its own hyperparameters takes one of these from a hash of its text
OTHER_COLOURS = {"sgd": "#999999", "adadelta": "#CC79A7", "rmsprop": "#56B4E9", "adam": "#999933",
                 "vsgd": "#882255", "cocob": "#332288", "drift-reset": "#44AA99"}
LEARNER_COLOURS = {**FIXED_COLOURS, **OTHER_COLOURS}
# Okabe–Ito again, black for `unknown`, so the seven classes' lines (Θ plots) stay apart for colour-blind readers
CLASS_LINE_COLOURS = ("#CC79A7", "#E69F00", "#009E73", "#D55E00", "#56B4E9", "#0072B2", "#000000")
SEED_STYLES = ("-", ":")  # below three seeds, each seed's curve itself, told apart by its line


def learner_colours(labels) -> dict:
    """One colour per learner label, the same in every plot of every report: a shipped learner by its name or its
    tuned spec ('adam', 'adam (tuned)', either with env overrides '[loss=tuned]') has its own; any other label
    (hyperparameters of its own) takes one of the less common learners' colours from a hash of its text."""
    others = list(OTHER_COLOURS.values())
    return {label: LEARNER_COLOURS.get(_learner_name(label)) or others[zlib.crc32(label.encode()) % len(others)]
            for label in labels}


def _learner_name(label: str) -> str:
    """The learner a label names when it carries no hyperparameters of its own: 'adam (tuned) [loss=tuned]' ->
    'adam'; 'adam:lr=0.1' and 'adam (custom)' -> themselves."""
    name = label.split(" [")[0]
    return name[:-len(" (tuned)")] if name.endswith(" (tuned)") else name


def seed_curves(ax, x, curves, label, colour, marker=None):
    """The mean over seeds (or worlds) of curves over `x` with the 95 % t band of the seeds around it, or, below
    three seeds, each seed's curve itself (docs/design.md "Intervals"); None or NaN points are left out."""
    curves = np.atleast_2d(np.asarray(curves, dtype=np.float64))
    if len(curves) < MIN_INTERVAL_VALUES:
        for k, curve in enumerate(curves):
            ax.plot(x, curve, label=label if k == 0 else None, linewidth=1, color=colour,
                    linestyle=SEED_STYLES[k % len(SEED_STYLES)], marker=marker, markersize=4)
        return
    with np.errstate(invalid="ignore"):
        pairs = [student_interval(c[np.isfinite(c)]) if np.isfinite(c).sum() > 1 else (np.nan, np.nan)
                 for c in curves.T]
    mean, half = (np.array(v) for v in zip(*pairs))
    ax.plot(x, mean, label=label, linewidth=1.2, color=colour, marker=marker, markersize=4)
    ax.fill_between(x, mean - half, mean + half, color=colour, alpha=0.15, linewidth=0)


def curves_label(n: int, unit: str) -> str:
    """What `seed_curves` drew over n seeds or worlds, for a title: 'mean ± 95 % CI (t), n = 5 worlds' (the mean
    and its band) or, below three, 'values, n = 2 worlds (solid: the first, dotted: the second)'."""
    text = f"{interval_label(n)} {unit}"
    return text + " (solid: the first, dotted: the second)" if 1 < n < MIN_INTERVAL_VALUES else text


def integer_ticks():
    """A tick locator that puts ticks on whole numbers only (frames, iterations, B)."""
    from matplotlib.ticker import MaxNLocator

    return MaxNLocator(integer=True)


def segment_spans(frames) -> list:
    """[(name, first frame, last frame)] of a run's segments, in stream order, from its per-frame columns."""
    names, index = frames["segment"], frames["frame"]
    starts = [0] + [k for k in range(1, len(names)) if names[k] != names[k - 1]]
    ends = starts[1:] + [len(names)]
    return [(str(names[a]), int(index[a]), int(index[b - 1])) for a, b in zip(starts, ends)]


def frame_axis(ax, switches, segments=None):
    """Integer frame ticks, a dashed black line at every switch, and, when given, each segment's name over
    its stretch of frames."""
    ax.xaxis.set_major_locator(integer_ticks())
    for k, start in enumerate(switches):
        ax.axvline(start, color="k", linestyle="--", linewidth=0.8)
        ax.annotate("switch" if len(switches) == 1 else f"switch {k + 1}", (start, 0.0),
                    xycoords=("data", "axes fraction"), xytext=(3, 3), textcoords="offset points", fontsize=8)
    if segments:
        top = ax.secondary_xaxis("top")
        top.set_xticks([(first + last) / 2 for _, first, last in segments],
                       labels=[f"segment {name}" for name, _, _ in segments], fontsize=8, style="italic")
        top.tick_params(length=0)


def mark_freeze(ax, frame, text: str = "Θ frozen from here"):
    """The frame from which a `partial` learner keeps its Θ (its first switch), as a dotted grey line."""
    ax.axvline(frame, color="#999999", linestyle=":", linewidth=2)
    ax.annotate(text, (frame, 0.5), xycoords=("data", "axes fraction"),
                xytext=(4, 0), textcoords="offset points", fontsize=8, color="#555555")
