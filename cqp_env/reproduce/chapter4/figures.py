"""Chapter 4's figures as PNG from the items' data (chapter4/items.py) in the report's conventions
(cqp_env/runs/plot_style.py): one column per loss, each learner in its report colour, the mean over worlds with
its Student-t 95 % band (each world's curve below three worlds), integer frame ticks, segments named and the switch
marked — per-frame accuracy (4.2), relative accuracy (4.6), Θ across the switch (4.8), the frames after the switch
(4.9) and accuracy against B (4.10)."""
from __future__ import annotations

import numpy as np

from cqp_env.core.classes import CLASS_NAMES, N_CLASSES
from cqp_env.reproduce.plots import finish, pyplot
from cqp_env.runs.plot_style import (CLASS_LINE_COLOURS, FIXED_COLOURS, frame_axis, integer_ticks, mark_freeze,
                                     seed_curves)

# fixed, online and partial CQP run frozen, adagrad-reset and partial (chapter4.LEARNERS): (colour, name) of each
ROLES = {"fixed": (FIXED_COLOURS["frozen"], "CQP (fixed Θ)"),
         "online": (FIXED_COLOURS["adagrad-reset"], "online CQP"),
         "partial": (FIXED_COLOURS["partial"], "partial online CQP")}
ORACLE = ("#000000", "oracle Θ (hindsight)")


def _curves(ax, x, curves, style, marker=None):
    """`seed_curves` in a (colour, name) style."""
    colour, name = style
    seed_curves(ax, x, curves, name, colour, marker)


def _loss_columns(plt, rows: int, losses, row_height: float, sharex=True, sharey="row"):
    """A figure of `rows` rows and one column per loss (axes always 2-d), room on the right for the legend."""
    return plt.subplots(rows, len(losses), figsize=(5.2 * len(losses) + 2.4, row_height * rows + 0.9),
                        sharex=sharex, sharey=sharey, squeeze=False)


def figure_4_2(data: dict, path, title: str):
    """Overall, referenced and unreferenced per-frame accuracy of fixed and online CQP, a column per loss, the
    oracle's Θ on the overall accuracy."""
    plt = pyplot()
    panels = (("accuracy", "overall"), ("accuracy_referenced", "superpixels with reference labels"),
              ("accuracy_unreferenced", "superpixels without reference labels"))
    losses = list(data["losses"])
    fig, axes = _loss_columns(plt, len(panels), losses, 2.6)
    for j, loss in enumerate(losses):
        for i, (column, what) in enumerate(panels):
            ax = axes[i, j]
            for role in ("fixed", "online"):
                series = data["losses"][loss][role][column]
                _curves(ax, series["frames"], series["per_seed"], ROLES[role])
            if column == "accuracy":
                frames = series["frames"]
                _curves(ax, frames, [[curve[f] for f in frames] for curve in data["oracle"]["per_seed"]], ORACLE)
            frame_axis(ax, data["switches"], data["segments"] if i == 0 else None)
            ax.set_ylim(0, 1.02)  # the band may reach past what an accuracy can be
            ax.set_title(f"{what}, {loss} loss", fontsize=9)
        axes[-1, j].set_xlabel("frame")
    for ax in axes[:, 0]:
        ax.set_ylabel("accuracy")
    return finish(fig, axes[0, -1], title, path)


def figure_4_6(data: dict, path, title: str):
    """Online − fixed accuracy per frame, a row per drive and a column per loss."""
    plt = pyplot()
    drives = list(data["drives"])
    losses = list(data["drives"][drives[0]])
    fig, axes = _loss_columns(plt, len(drives), losses, 2.3, sharex=False)
    for i, drive in enumerate(drives):
        for j, loss in enumerate(losses):
            ax, series = axes[i, j], data["drives"][drive][loss]
            _curves(ax, series["frames"], series["per_seed"], (ROLES["online"][0], "online − fixed CQP"))
            ax.axhline(0, color="#999999", linewidth=0.8)
            frame_axis(ax, series["switches"], series["segments"])
            ax.set_title(f"drive_{drive}, {loss} loss", fontsize=9)
        axes[i, 0].set_ylabel("Δ accuracy")
    for ax in axes[-1]:
        ax.set_xlabel("frame")
    return finish(fig, axes[0, -1], title, path)


def figure_4_8(data: dict, path, title: str):
    """Online CQP's unary and on-diagonal Θ across the switch, a column per loss (each with its own scale)."""
    plt = pyplot()
    losses = list(data["losses"])
    fig, axes = _loss_columns(plt, 2, losses, 3.3, sharey=False)
    for j, loss in enumerate(losses):
        theta = data["losses"][loss]["theta"]
        for i, what in enumerate(("unary", "on-diagonal pairwise")):
            ax = axes[i, j]
            for k in range(N_CLASSES):
                series = theta[f"theta_{i * N_CLASSES + k}"]
                _curves(ax, series["frames"], series["per_seed"], (CLASS_LINE_COLOURS[k], CLASS_NAMES[k]))
            frame_axis(ax, data["switches"], data["segments"] if i == 0 else None)
            ax.set_title(f"{what} weights θ[{i * N_CLASSES}..{(i + 1) * N_CLASSES - 1}], {loss} loss", fontsize=9)
        axes[-1, j].set_xlabel("frame")
    for ax in axes[:, 0]:
        ax.set_ylabel("θ")
    return finish(fig, axes[0, -1], title, path, legend_size=7)


def figure_4_9(data: dict, path, title: str):
    """Accuracy over the first frames after the switch of fixed, partial and online CQP and the oracle's Θ, a
    column per loss; partial keeps its Θ from the switch on."""
    plt = pyplot()
    losses = list(data["losses"])
    fig, axes = _loss_columns(plt, 1, losses, 4.0)
    for j, loss in enumerate(losses):
        ax, curves = axes[0, j], data["losses"][loss]["curves"]
        for role, series in curves.items():
            _curves(ax, series["offsets"], series["per_seed"], ROLES[role])
        _curves(ax, data["oracle"]["offsets"], data["oracle"]["per_seed"], ORACLE)
        if "partial" in curves:
            mark_freeze(ax, 0, "partial: Θ frozen from the switch")
        ax.xaxis.set_major_locator(integer_ticks())
        ax.set_ylim(0, 1.02)
        ax.set_xlabel(f"frames after the switch (frame {data['switch']})")
        ax.set_title(f"{loss} loss", fontsize=9)
    axes[0, 0].set_ylabel("accuracy")
    return finish(fig, axes[0, -1], title, path)


def figure_4_10(data: dict, path, title: str):
    """Accuracy and macro F1 of online CQP against B, a column per loss; fixed Θ and the oracle's, which no B
    changes, as lines across."""
    plt = pyplot()
    losses = list(data["losses"])
    metrics = (("accuracy", "accuracy"), ("macro_f1", "macro F1"))
    fig, axes = _loss_columns(plt, len(metrics), losses, 3.0)
    for j, loss in enumerate(losses):
        entry = data["losses"][loss]
        bs = sorted(int(b) for b in entry["B"])
        ends = [bs[0], bs[-1]]
        for i, (key, name) in enumerate(metrics):
            ax = axes[i, j]
            per_world = np.array([entry["B"][str(b)]["per_seed"][key] for b in bs], dtype=np.float64).T
            _curves(ax, bs, per_world, ROLES["online"], marker="o")
            _curves(ax, ends, [[v, v] for v in entry["fixed"]["per_seed"][key]], ROLES["fixed"])
            _curves(ax, ends, [[v, v] for v in data["oracle"]["per_seed"][f"oracle_{key}"]], ORACLE)
            ax.set_xticks(bs)
            ax.set_title(f"{name}, {loss} loss", fontsize=9)
            axes[i, 0].set_ylabel(name)
        axes[-1, j].set_xlabel("B (frames per update window)")
    for ax in axes[:, 0]:  # the band may reach past what an accuracy or an F1 can be
        low, high = ax.get_ylim()
        ax.set_ylim(max(low, 0.0), min(high, 1.02))
    return finish(fig, axes[0, -1], title, path)
