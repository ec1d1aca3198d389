"""Chapter 3's figures as PNG plus their data: CQP's labelling and objective over iterations for one frame
(Figures 3.9 and 3.10), solve time against m (Figure 3.12), and F1 against the pairwise weight (the grid search),
lines in the report's Okabe–Ito palette (cqp_env/runs/plot_style.py)."""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cqp_env.core.classes import CLASS_COLOURS, CLASS_NAMES
from cqp_env.core.storage import write_text_atomic
from cqp_env.reproduce.plots import finish, pyplot, save_figure
from cqp_env.core.palette import METHOD_STYLE, OKABE_ITO
from cqp_env.runs.plot_style import integer_ticks, seed_curves
from cqp_env.crf import objective
from cqp_env.crf.compare import run_and_report
from cqp_env.crf.cqp import coefficients, fixed_point_step, initial_mu, relaxed_value
from cqp_env.crf.reduction import reduce_problem
from cqp_env.reproduce.chapter3.energy import size_accuracy
# matplotlib is imported inside the figure functions (see reproduce/plots.py): it is slow to load and the tables need none of it

FIGURE_3_9_ITERATIONS = (0, 1, 2, 3, 4, 5, 6, 7, 8)  # the thesis shows iterations up to the 8th, then the last


@dataclass
class Trace:
    """CQP's iterates on one frame: labels (iterations+1 × m), relaxed J(μ), discrete constrained objective."""

    labels: np.ndarray
    relaxed: list
    discrete: list


def cqp_trace(problem, theta, pairwise: str, iterations: int) -> Trace:
    """Run `iterations` fixed-point updates of CQP (Eq. 3.18/3.19) from its start, keeping every iterate."""
    reduction = reduce_problem(problem, pairwise, True)
    coef = coefficients(reduction, theta)
    mu = initial_mu(coef)
    labels, relaxed, discrete = [], [], []
    for _ in range(iterations + 1):
        step = fixed_point_step(reduction, coef, mu)
        labels.append(mu.argmax(axis=1)[reduction.node])
        relaxed.append(relaxed_value(coef, mu, step))
        discrete.append(objective(problem, theta, labels[-1], constrained=True, pairwise=pairwise))
        mu = step.mu_next
    return Trace(labels=np.array(labels), relaxed=relaxed, discrete=discrete)


def painted(problem, labels) -> np.ndarray:
    """H×W×3 image of a superpixel labelling in the class colours (−1, no ground truth, in black)."""
    colours = np.vstack([CLASS_COLOURS, [[0, 0, 0]]])
    return colours[np.where(np.asarray(labels) < 0, len(CLASS_COLOURS), labels)][problem.superpixels]


def figure_3_9(problem, trace: Trace, image, path, caption: str) -> Path:
    """The camera image, the ground truth, and CQP's labelling at iterations 0 (unaries), 1…8 and the last."""
    from matplotlib.patches import Patch

    plt = pyplot()
    last = len(trace.labels) - 1
    panels = [("image", image), ("ground truth (superpixel majority)", painted(problem, problem.gt))]
    panels += [(f"iteration {k}" + (" (normalised unaries)" if k == 0 else ""), painted(problem, trace.labels[k]))
               for k in FIGURE_3_9_ITERATIONS if k < last]
    panels.append((f"iteration {last} (final)", painted(problem, trace.labels[last])))
    rows = (len(panels) + 2) // 3
    figure, axes = plt.subplots(rows, 3, figsize=(15, 1.75 * rows + 0.8))
    for ax in axes.ravel():
        ax.axis("off")
    for ax, (title, picture) in zip(axes.ravel(), panels):
        if picture is not None:
            ax.imshow(picture)
        ax.set_title(title, fontsize=9)
    figure.legend(handles=[Patch(color=CLASS_COLOURS[k] / 255, label=name) for k, name in enumerate(CLASS_NAMES)],
                  loc="lower center", ncol=len(CLASS_NAMES), fontsize=8)
    figure.suptitle(caption, fontsize=10)
    figure.tight_layout(rect=(0, 0.04, 1, 0.96))
    return save_figure(figure, path)


def figure_3_10(trace: Trace, path, caption: str) -> Path:
    """J(μ) of the relaxation and the discrete constrained objective of its argmax, against iterations."""
    plt = pyplot()
    figure, ax = plt.subplots(figsize=(8, 4))
    ax.plot(range(len(trace.relaxed)), trace.relaxed, marker=".", color=OKABE_ITO[4], label="relaxed J(μ) (Eq. 3.17)")
    ax.plot(range(len(trace.discrete)), trace.discrete, marker=".", color=OKABE_ITO[5],
            label="objective of the argmax labelling")
    ax.xaxis.set_major_locator(integer_ticks())
    ax.set_xlabel("iteration")
    ax.set_ylabel("objective (maximised)")
    ax.grid(alpha=0.3)
    return finish(figure, ax, caption, path)


def write_trace_data(trace: Trace, problem, path, about: dict) -> Path:
    """The data behind Figures 3.9/3.10: per iteration J, discrete objective, accuracy and labels changed."""
    changed = [0] + [int(np.sum(a != b)) for a, b in zip(trace.labels[1:], trace.labels[:-1])]
    rows = [{"iteration": k, "relaxed_objective": trace.relaxed[k], "objective": trace.discrete[k],
             "accuracy": size_accuracy(problem, trace.labels[k]), "labels_changed": changed[k]}
            for k in range(len(trace.labels))]
    return write_text_atomic(path, json.dumps({**about, "iterations": rows}, indent=1))


def grid_figure(values: dict, chosen: dict, path, caption: str) -> Path:
    """Training-world F1 against the pairwise weight ({method: {weight: [F1 per world]}}), one line per method:
    the mean over worlds with its 95 % t band (each world's curve below three), the chosen weight starred."""
    plt = pyplot()
    figure, ax = plt.subplots(figsize=(9, 4.8))
    for method, points in values.items():
        weights = sorted(points)
        colour, marker = METHOD_STYLE[method]
        seed_curves(ax, weights, np.array([points[w] for w in weights], dtype=np.float64).T, method, colour, marker)
        if method in chosen:
            ax.plot([chosen[method]], [np.nanmean(points[chosen[method]])], marker="*", markersize=14, color=colour)
    ax.set_xscale("log")
    ax.set_ylim(0, 1.02)  # the band may reach past what an F1 can be
    ax.axvline(1.0, color="#999999", linestyle=":", linewidth=1)
    ax.set_xlabel("pairwise weight (unary weight 1; unit Θ at 1; ★ the weight chosen by the highest mean)")
    ax.set_ylabel("macro F1 on training worlds")
    ax.grid(alpha=0.3, which="both")
    return finish(figure, ax, caption, path)


def figure_3_12(folder, sizes, repeats: int, general_budget: float) -> Path:
    """Solve time against m (cqp_env.crf.compare on random problems): solver_comparison.json and solver_times.png."""
    run_and_report(sizes=sizes, repeats=repeats, general_budget=general_budget, pairwise="contrast", out=folder,
                   resume=True, table_size=max(sizes), progress=False, echo=lambda text: None,
                   min_timed=0.5 if repeats > 1 else 0.0)
    return Path(folder) / "solver_times.png"
