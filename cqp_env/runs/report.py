"""Reports of finished runs: a learner × metric table (mean ± 95 % t interval over seeds) and the thesis's plots —
per-frame accuracy (Figure 4.2), Θ over time with switches marked (Figure 4.8) and the first frames
after a switch (Figure 4.9). Where `cqp-env oracle` files lie beside the runs: headroom per segment
(oracle − frozen accuracy), each learner's regret to the oracle (oracle − learner accuracy, per frame,
summed over frames) and its cumulative regret over frames. Each learner keeps one colour in every plot.

>>> from cqp_env.runs.report import write_report
>>> print(write_report("results"))  # doctest: +SKIP
"""
from __future__ import annotations

import json
import zlib
from collections import defaultdict
from pathlib import Path

import numpy as np

import learners
from cqp_env.core.classes import CLASS_NAMES, N_CLASSES
from cqp_env.core.metrics import student_interval
from cqp_env.runs.runner import learner_slug, read_csv
from cqp_env.core.storage import atomic_open, write_text_atomic
# matplotlib is imported inside the plotting functions: it is slow to load and the tables need none of it

ORACLE_PREFIX = "oracle__"  # oracle files (cqp-env oracle) lie beside the runs: <scenario>/oracle[__k=v]__seed<k>.json
UNARY_COLUMNS = [f"theta_{i}" for i in range(N_CLASSES)]
ON_DIAG_COLUMNS = [f"theta_{N_CLASSES + i}" for i in range(N_CLASSES)]


def collect(results_dir) -> dict:
    """{scenario: {learner: [(summary, per-frame columns), ...] sorted by seed}} of every finished run."""
    results = defaultdict(lambda: defaultdict(list))
    found = [p for p in sorted(Path(results_dir).glob("*/*__seed*.json")) if not p.name.startswith(ORACLE_PREFIX)]
    if not found:
        raise FileNotFoundError(f"{results_dir}: no finished runs (<scenario>/<learner>__seed<k>.json)")
    for path in found:
        try:
            summary = json.loads(path.read_text())
        except json.JSONDecodeError as error:
            raise ValueError(f"{path}: not a run summary ({error})") from None
        frames = read_csv(path.with_suffix(".csv"))
        results[summary["scenario"]][run_label(summary)].append((summary, frames))
    for learners in results.values():
        for runs in learners.values():
            runs.sort(key=lambda run: run[0]["seed"])
    return results


def collect_oracles(results_dir) -> dict:
    """{scenario: {(seed, env overrides as JSON): oracle file contents}} of every oracle file."""
    oracles = defaultdict(dict)
    for path in sorted(Path(results_dir).glob(f"*/{ORACLE_PREFIX}*seed*.json")):
        try:
            oracle = json.loads(path.read_text())
        except json.JSONDecodeError as error:
            raise ValueError(f"{path}: not an oracle file ({error})") from None
        oracles[oracle["scenario"]][_oracle_key(oracle)] = oracle
    return oracles


def _oracle_key(record) -> tuple:
    """What pairs a run with its oracle: the seed (the same frames) and the env overrides (the same CRF)."""
    return int(record["seed"]), json.dumps(record.get("env_overrides") or {}, sort_keys=True)


def learner_colours(labels) -> dict:
    """One colour per learner label, the same in every plot of every report: a registered learner's plain
    name keeps its place in `learners.available()`, any other label (hyperparameters, env overrides) takes a
    colour from a hash of its text."""
    from matplotlib import colormaps

    palette = colormaps["tab20"].colors
    names = learners.available()
    return {label: palette[names.index(label) % len(palette)] if label in names
            else palette[zlib.crc32(label.encode()) % len(palette)] for label in labels}


def run_label(summary) -> str:
    """A run's row in the tables: its learner spec, plus any env options the run overrode."""
    return summary["learner"] + _overrides_label(summary.get("env_overrides"))


def _overrides_label(overrides) -> str:
    return " [" + ",".join(f"{k}={v}" for k, v in sorted(overrides.items())) + "]" if overrides else ""


def _mean_interval(values) -> str:
    """'mean ± half-width of the 95 % t interval over seeds', or the plain value of a single seed."""
    values = np.asarray(values, dtype=np.float64)
    values = values[np.isfinite(values)]
    if not len(values):
        return "n/a"
    mean, half = student_interval(values)
    return f"{mean:.4f}" if len(values) == 1 else f"{mean:.4f} ± {half:.4f}"


def _over_seeds(counts) -> str:
    """'seed k' / 'mean over N seeds' for titles and table captions."""
    counts = sorted(set(counts))
    return "one seed" if counts == [1] else f"mean over {'/'.join(map(str, counts))} seeds"


def summary_table(learners: dict, metrics) -> str:
    """Markdown table: one row per learner, each metric's mean over seeds ± its 95 % t interval (the value
    alone for one seed)."""
    header = "| learner | seeds | " + " | ".join(metrics) + " |"
    lines = [header, "|" + "---|" * (len(metrics) + 2)]
    for learner, runs in learners.items():
        cells = [_mean_interval([run[0].get(metric, np.nan) for run in runs]) for metric in metrics]
        lines.append(f"| {learner} | {len(runs)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def headroom_table(oracles: dict) -> str:
    """Markdown table: per segment, the accuracy of Θ = 1, the oracle and the loss oracle, and the headroom
    oracle − frozen (mean ± 95 % t interval over the oracle files' seeds)."""
    rows = defaultdict(list)
    for (_, overrides), oracle in sorted(oracles.items()):
        for segment in oracle["segments"]:
            rows[segment["name"] + _overrides_label(json.loads(overrides))].append(segment)
    lines = ["| segment | frames | seeds | frozen | oracle | headroom | loss oracle |", "|" + "---|" * 7]
    for label, segments in rows.items():
        frozen = np.array([s["frozen"]["accuracy"] for s in segments], dtype=np.float64)
        oracle = np.array([s["oracle"]["accuracy"] for s in segments], dtype=np.float64)
        local = [s["loss_oracle"]["accuracy"] for s in segments]
        cells = [_mean_interval(v) for v in (frozen, oracle, oracle - frozen, local)]
        lines.append(f"| {label} | {segments[0]['frames']} | {len(segments)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def frame_regret(oracle: dict, frames: dict) -> np.ndarray:
    """Oracle − learner accuracy on each scored frame of a run (NaN where either is missing)."""
    per_frame = np.concatenate([np.asarray(s["frame_accuracy"]["oracle"], dtype=np.float64) for s in oracle["segments"]])
    index = frames["frame"].astype(int)
    inside = index < len(per_frame)
    regret = np.full(len(index), np.nan)
    regret[inside] = per_frame[index[inside]] - frames["accuracy"][inside]
    return regret


def _regrets(runs, oracles) -> list:
    """(run, per-frame regret) of each run that has an oracle file of its seed and env overrides."""
    paired = [(run, oracles.get(_oracle_key(run[0]))) for run in runs]
    return [(run, frame_regret(oracle, run[1])) for run, oracle in paired if oracle is not None]


def regret_table(learners: dict, oracles: dict) -> str:
    """Markdown table: each learner's regret to the oracle summed over each segment's frames and over the
    whole stream (mean ± 95 % t interval over the seeds with an oracle file); "" when no run has one."""
    names = [s["name"] for s in next(iter(oracles.values()))["segments"]]
    lines = ["| learner | seeds | " + " | ".join(names) + " | total |", "|" + "---|" * (len(names) + 3)]
    for learner, runs in learners.items():
        sums = np.array([[np.nansum(regret[frames["segment"] == name]) for name in names] + [np.nansum(regret)]
                         for (_, frames), regret in _regrets(runs, oracles)])
        if len(sums):
            lines.append(f"| {learner} | {len(sums)} | " + " | ".join(_mean_interval(c) for c in sums.T) + " |")
    return "\n".join(lines) if len(lines) > 2 else ""


def plot_regret(learners: dict, oracles: dict, switches, path):
    """Cumulative regret to the oracle over frames (mean over seeds), one line per learner."""
    import matplotlib.pyplot as plt

    colours = learner_colours(learners)
    fig, ax = plt.subplots(figsize=(11, 4))
    for learner, runs in learners.items():
        paired = _regrets(runs, oracles)
        if paired:
            frames = paired[0][0][1]["frame"]
            curves = [np.cumsum(np.nan_to_num(r)) for (_, f), r in paired if np.array_equal(f["frame"], frames)]
            ax.plot(frames, np.mean(curves, axis=0), label=learner, linewidth=1.2, color=colours[learner])
    _mark_switches(ax, switches)
    ax.set_xlabel("frame")
    ax.set_ylabel("Σ (oracle − learner accuracy)")
    ax.set_title(f"Cumulative regret to the hindsight oracle ({_over_seeds(len(r) for r in learners.values())})",
                 fontsize=10)
    _save_plot(fig, ax, path)


def _mean_over_seeds(runs, column):
    frames = runs[0][1]["frame"]
    stacked = np.vstack([run[1][column] for run in runs if np.array_equal(run[1]["frame"], frames)])
    return frames, np.nanmean(stacked, axis=0) if np.isfinite(stacked).any() else stacked[0]


def plot_accuracy(learners: dict, switches, path):
    """Figure 4.2: overall accuracy per frame, and on superpixels with / without reference labels."""
    import matplotlib.pyplot as plt

    panels = (("accuracy", "overall"), ("accuracy_referenced", "with reference labels"),
              ("accuracy_unreferenced", "without reference labels"))
    colours = learner_colours(learners)
    fig, axes = plt.subplots(len(panels), 1, figsize=(11, 8), sharex=True)
    for ax, (column, title) in zip(axes, panels):
        for learner, runs in learners.items():
            if column in runs[0][1]:
                frames, values = _mean_over_seeds(runs, column)
                ax.plot(frames, values, label=learner, linewidth=1, color=colours[learner])
        _mark_switches(ax, switches)
        ax.set_ylabel("accuracy")
        ax.set_title(f"Per-frame accuracy, {title} ({_over_seeds(len(r) for r in learners.values())})", fontsize=10)
    axes[-1].set_xlabel("frame")
    _save_plot(fig, axes[0], path)


def plot_theta(learner: str, runs, switches, path):
    """Figure 4.8: unary and on-diagonal pairwise weights of Θ over time (first seed), switches marked."""
    import matplotlib.pyplot as plt

    frames = runs[0][1]["frame"]
    fig, axes = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
    for ax, columns, title in ((axes[0], UNARY_COLUMNS, "unary"), (axes[1], ON_DIAG_COLUMNS, "on-diagonal pairwise")):
        for name, column in zip(CLASS_NAMES, columns):
            ax.plot(frames, runs[0][1][column], label=name, linewidth=1)
        _mark_switches(ax, switches)
        ax.set_ylabel("θ")
        ax.set_title(f"{learner}: {title} parameters (seed {runs[0][0]['seed']})", fontsize=10)
    axes[1].set_xlabel("frame")
    _save_plot(fig, axes[0], path, legend_size=7)


def plot_recovery(learners: dict, switches, recovery_frames, path):
    """Figure 4.9: accuracy over the first frames after each switch (mean over switches and seeds)."""
    import matplotlib.pyplot as plt

    colours = learner_colours(learners)
    fig, ax = plt.subplots(figsize=(8, 4))
    offsets = np.arange(recovery_frames)
    for learner, runs in learners.items():
        curves = []
        for _, frames in runs:
            for start in switches:
                curve = np.full(recovery_frames, np.nan)
                chosen = (frames["frame"] >= start) & (frames["frame"] < start + recovery_frames)
                curve[(frames["frame"][chosen] - start).astype(int)] = frames["accuracy"][chosen]
                curves.append(curve)
        ax.plot(offsets, np.nanmean(curves, axis=0), label=learner, linewidth=1.2, color=colours[learner])
    ax.set_xlabel("frames after the switch")
    ax.set_ylabel("accuracy")
    ax.set_title(f"First {recovery_frames} frames after a switch ({_over_seeds(len(r) for r in learners.values())})",
                 fontsize=10)
    _save_plot(fig, ax, path)


def _save_plot(fig, legend_axes, path, legend_size=8):
    """The legend right of `legend_axes`, then the figure as a PNG written atomically (a report never leaves a
    half-written plot), and closed."""
    import matplotlib.pyplot as plt

    legend_axes.legend(fontsize=legend_size, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    with atomic_open(path) as handle:
        fig.savefig(handle, format="png", dpi=110)
    plt.close(fig)


def _mark_switches(ax, switches):
    """A dashed line labelled "switch" at the first frame of every segment after the first."""
    for k, start in enumerate(switches):
        ax.axvline(start, color="k", linestyle="--", linewidth=0.8)
        ax.annotate("switch" if len(switches) == 1 else f"switch {k + 1}", (start, 1),
                    xycoords=("data", "axes fraction"), xytext=(3, -12), textcoords="offset points", fontsize=8)


def write_report(results_dir, metrics=None) -> str:
    """Write report.md and the plots into each scenario's folder; return the tables as Markdown."""
    import matplotlib

    matplotlib.use("Agg")
    results_dir = Path(results_dir)
    sections = []
    oracles = collect_oracles(results_dir)
    for scenario, learners in sorted(collect(results_dir).items()):
        first = next(iter(learners.values()))[0][0]
        switches, recovery = first["switch_frames"], first["recovery_frames"]
        chosen = list(metrics or ["accuracy", "macro_precision", "macro_recall", "macro_accuracy", "macro_f1"]
                      + (["recovery"] if switches and "recovery" not in (metrics or []) else []))
        folder = results_dir / scenario
        table = summary_table(learners, chosen)
        stand_ins = sorted({f"{s['segment']}: {s['stand_in']}" for runs in learners.values()
                            for run in runs for s in run[0].get("stand_ins", [])})
        notes = [f"switches at frames {switches}; recovery = mean accuracy over the {recovery} frames after each"
                 if switches else "no switch in this scenario"]
        if stand_ins:
            notes.append("KITTI drives absent, simulated stand-ins used: " + "; ".join(stand_ins))
        plots = ["accuracy.png"]
        plot_accuracy(learners, switches, folder / "accuracy.png")
        for learner, runs in learners.items():
            if any(np.ptp(runs[0][1][c]) > 0 for c in UNARY_COLUMNS + ON_DIAG_COLUMNS):
                name = f"theta_{learner_slug(learner)}.png"
                plot_theta(learner, runs, switches, folder / name)
                plots.append(name)
        if switches:
            plot_recovery(learners, switches, recovery, folder / "recovery.png")
            plots.append("recovery.png")
        caption = f"{_over_seeds(len(r) for r in learners.values())}" + (
            "" if all(len(r) == 1 for r in learners.values()) else ", ± the 95 % t interval over seeds")
        section = f"## {scenario} ({caption})\n\n{table}\n\n" + "\n".join(f"- {n}" for n in notes) + "\n"
        if oracles.get(scenario):
            section += ("\n### Headroom: the hindsight oracle (best fixed Θ from ground truth, chosen on the frames "
                        "it is scored on), accuracy\n\n" + headroom_table(oracles[scenario]) + "\n")
            regret = regret_table(learners, oracles[scenario])
            if regret:
                section += "\n### Regret to the oracle: Σ over frames of (oracle − learner accuracy)\n\n" + regret + "\n"
                plot_regret(learners, oracles[scenario], switches, folder / "regret.png")
                plots.append("regret.png")
        write_text_atomic(folder / "report.md", section + "\n" + "\n".join(f"![{p}]({p})" for p in plots) + "\n")
        sections.append(section)
    return "\n".join(sections)
