"""Chapter 4's figures as PNG from the items' data (chapter4_items): per-frame accuracy (4.2), relative accuracy
(4.6), Θ across the switch (4.8), the frames after the switch (4.9) and accuracy against B (4.10)."""
from __future__ import annotations

import numpy as np

from cqp_env.core.classes import CLASS_NAMES, N_CLASSES
from cqp_env.reproduce.plots import pyplot, save_figure

LEARNER_STYLE = {"fixed": ("tab:blue", "CQP (fixed Θ)"), "online": ("tab:red", "online CQP"),
                 "partial": ("tab:green", "partial online CQP")}
LOSS_STYLE = {"thesis": "-", "tuned": "--"}


def _line(ax, x, entry, colour, label, style="-"):
    mean = np.array([np.nan if v is None else v for v in entry["mean"]], dtype=np.float64)
    half = np.array([0.0 if v is None else v for v in entry["interval"]], dtype=np.float64)
    ax.plot(x, mean, style, color=colour, label=label, linewidth=1.2)
    ax.fill_between(x, mean - half, mean + half, color=colour, alpha=0.12, linewidth=0)


def figure_4_2(data: dict, path, caption: str):
    """Overall, referenced and unreferenced per-frame accuracy, fixed and online, each loss, oracle dotted."""
    plt = pyplot()
    panels = (("accuracy", "overall"), ("accuracy_referenced", "superpixels with reference labels"),
              ("accuracy_unreferenced", "superpixels without reference labels"))
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    for ax, (column, title) in zip(axes, panels):
        for loss, entry in data["losses"].items():
            for learner in ("fixed", "online"):
                colour, name = LEARNER_STYLE[learner]
                series = entry[learner][column]
                _line(ax, series["frames"], series, colour, f"{name}, {loss} loss", LOSS_STYLE.get(loss, ":"))
        if column == "accuracy":
            frames = next(iter(data["losses"].values()))["fixed"]["accuracy"]["frames"]
            ax.plot(frames, [data["oracle"]["mean"][f] for f in frames], ":", color="k", label="oracle Θ")
        ax.set_ylabel("accuracy")
        ax.set_title(title, fontsize=9)
    axes[0].legend(fontsize=7, loc="lower left")
    axes[-1].set_xlabel("frame")
    fig.suptitle(caption, fontsize=9)
    return save_figure(fig, path)


def figure_4_6(data: dict, path, caption: str):
    """Online − fixed accuracy per frame, one panel per drive, each loss."""
    plt = pyplot()
    drives = list(data["drives"])
    fig, axes = plt.subplots(len(drives), 1, figsize=(10, 2.3 * len(drives) + 0.6), sharex=False, squeeze=False)
    for ax, drive in zip(axes[:, 0], drives):
        for loss, series in data["drives"][drive].items():
            _line(ax, series["frames"], series, "tab:red", f"{loss} loss", LOSS_STYLE.get(loss, ":"))
        ax.axhline(0, color="k", linewidth=0.6)
        ax.set_ylabel("Δ accuracy")
        ax.set_title(f"drive_{drive}", fontsize=9)
        ax.legend(fontsize=7)
    axes[-1, 0].set_xlabel("frame")
    fig.suptitle(caption, fontsize=9)
    return save_figure(fig, path)


def figure_4_8(data: dict, path, caption: str):
    """Unary and on-diagonal Θ of the online learner across the switch (mean over worlds), each loss."""
    plt = pyplot()
    losses = list(data["losses"])
    fig, axes = plt.subplots(2, len(losses), figsize=(6 * len(losses), 6), sharex=True, squeeze=False)
    colours = plt.get_cmap("tab10").colors
    for j, loss in enumerate(losses):
        theta = data["losses"][loss]["theta"]
        for i, (ax, title) in enumerate(((axes[0, j], "unary"), (axes[1, j], "on-diagonal pairwise"))):
            for k in range(N_CLASSES):
                series = theta[f"theta_{i * N_CLASSES + k}"]
                ax.plot(series["frames"], series["mean"], color=colours[k], label=CLASS_NAMES[k], linewidth=1)
            ax.axvline(data["switch"], color="k", linestyle="--", linewidth=0.8)
            ax.annotate("A", (data["switch"], 1), xycoords=("data", "axes fraction"), xytext=(3, -12),
                        textcoords="offset points", fontsize=8)
            ax.set_title(f"{title}, {loss} loss", fontsize=9)
            ax.set_ylabel("θ")
        axes[1, j].set_xlabel("frame")
    axes[0, 0].legend(fontsize=6, loc="upper left")
    fig.suptitle(caption, fontsize=9)
    return save_figure(fig, path)


def figure_4_9(data: dict, path, caption: str):
    """Accuracy over the first frames after the switch: fixed, partial and online per loss, the oracle's Θ."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for loss, entry in data["losses"].items():
        for learner, series in entry["curves"].items():
            colour, name = LEARNER_STYLE[learner]
            _line(ax, series["offsets"], series, colour, f"{name}, {loss} loss", LOSS_STYLE.get(loss, ":"))
    ax.plot(range(data["frames_after"]), data["oracle"]["mean"], ":", color="k", label="oracle Θ")
    ax.set_xlabel("frames after the switch")
    ax.set_ylabel("accuracy")
    ax.legend(fontsize=7)
    fig.suptitle(caption, fontsize=9)
    return save_figure(fig, path)


def figure_4_10(data: dict, path, caption: str):
    """Accuracy and macro F1 of the online learner against B, each loss, fixed and the oracle as lines."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, key in zip(axes, ("accuracy", "macro_f1")):
        for loss, entry in data["losses"].items():
            bs = [int(b) for b in entry["B"]]
            means = [entry["B"][str(b)][key] for b in bs]
            halves = [entry["B"][str(b)][f"{key}_interval"] for b in bs]
            ax.errorbar(bs, means, yerr=halves, marker="o", capsize=3, linestyle=LOSS_STYLE.get(loss, ":"),
                        color="tab:red", label=f"online CQP, {loss} loss")
            ax.axhline(entry["fixed"][key], color="tab:blue", linestyle=LOSS_STYLE.get(loss, ":"), linewidth=0.8,
                       label=f"fixed Θ, {loss} loss")
        ax.axhline(data["oracle"][f"oracle_{key}"], color="k", linestyle=":", linewidth=0.8, label="oracle Θ")
        ax.set_xlabel("B (frames per update window)")
        ax.set_ylabel(key)
    axes[0].legend(fontsize=7)
    fig.suptitle(caption, fontsize=9)
    return save_figure(fig, path)
