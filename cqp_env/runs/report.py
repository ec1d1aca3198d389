"""Reports of finished runs: a learner × metric table (mean ± 95 % CI (t) over seeds, unpaired), each learner's
difference to the frozen Θ in the ranked metric (paired by run key, with its verdict) and the thesis's plots —
per-frame accuracy (Figure 4.2), Θ over time with switches marked (Figure 4.8) and the first frames
after a switch (Figure 4.9). Where `cqp-env oracle` files lie beside the runs: headroom per segment
(oracle − frozen accuracy), each learner's regret to the oracle (oracle − learner accuracy, per frame,
summed over frames) and its cumulative regret over frames. Each learner keeps one colour in every plot.

>>> from cqp_env.runs.report import write_report
>>> print(write_report("results"))  # doctest: +SKIP
"""
from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from cqp_env.core.classes import CLASS_NAMES, N_CLASSES
from cqp_env.core.metrics import MIN_INTERVAL_VALUES, format_interval, interval_label
from cqp_env.core.paired import DIFFERENCE_LABEL, decide_family, difference_cell, pair_runs
from cqp_env.runs.learner_specs import short_labels
from cqp_env.runs.plot_style import (CLASS_LINE_COLOURS, frame_axis, integer_ticks, learner_colours, mark_freeze,
                                    seed_curves, segment_spans)
from cqp_env.oracle import oracle_frame_accuracy
from cqp_env.runs.runner import learner_slug, read_csv
from cqp_env.core.storage import atomic_open, write_text_atomic
# matplotlib is imported inside the plotting functions: it is slow to load and the tables need none of it

ORACLE_PREFIX = "oracle__"  # oracle files (cqp-env oracle) lie beside the runs: <scenario>/oracle[__k=v]__seed<k>.json
THETA_COLUMNS = [f"theta_{i}" for i in range(3 * N_CLASSES)]
BASELINE = "frozen"  # what the paired column compares every learner with
DELTA = 0.01  # one point of the ranked metric: what a verdict calls equivalent (core.paired.decide's δ)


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
        results[summary["scenario"]][summary["learner"], json.dumps(summary.get("env_overrides") or {})].append(
            (summary, frames))
    labels = short_labels({learner for by_learner in results.values() for learner, _ in by_learner})
    ranked = {}
    for scenario, by_learner in results.items():
        for runs in by_learner.values():
            runs.sort(key=lambda run: run[0]["seed"])
        rows = {labels[learner] + _overrides_label(json.loads(overrides)): runs
                for (learner, overrides), runs in by_learner.items()}
        ranked[scenario] = dict(sorted(rows.items(), key=lambda row: (-_rank_value(row[1]), row[0])))
    return ranked


def ranked_metric(runs) -> str:
    """What a report ranks learners by and pairs them on: recovery where the scenario has a switch, else accuracy."""
    return "recovery" if runs[0][0].get("switch_frames") else "accuracy"


def _rank_value(runs) -> float:
    """The ranked metric's mean over seeds; ties by label (the demo's closing sentence ranks the same way)."""
    values = [run[0].get(ranked_metric(runs), np.nan) for run in runs]
    return float(np.nanmean(values)) if np.any(np.isfinite(values)) else -np.inf


def _overrides_of(runs) -> str:
    return json.dumps(runs[0][0].get("env_overrides") or {}, sort_keys=True)


def frozen_pairings(learners: dict) -> dict:
    """{label: Pairing} of every learner's ranked metric against the frozen Θ's runs of the same env overrides,
    matched by run key (core.paired.pair_runs); learners without such frozen runs are absent."""
    frozen = {_overrides_of(runs): runs for runs in learners.values() if runs[0][0]["learner"] == BASELINE}
    pairings = {}
    for label, runs in learners.items():
        base = frozen.get(_overrides_of(runs))
        if base is not None and runs is not base:
            metric = ranked_metric(runs)
            pairings[label] = pair_runs([run[0] for run in runs], [run[0] for run in base],
                                        lambda summary: summary.get(metric, np.nan))
    return pairings


def frozen_decisions(pairings: dict) -> dict:
    """{label: Decision} at δ = 0.01, the learners of a scenario one family under Holm; differences that are not
    finite (a metric a run could not score) left out."""
    differences = {label: p.differences[np.isfinite(p.differences)] for label, p in pairings.items()}
    return decide_family(differences, delta=DELTA)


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


COLUMN_GLOSS = {
    "accuracy": "share of pixels (superpixels by size) labelled right, over the stream's frames",
    "macro_precision": "mean over the six classes other than unknown of each class's precision",
    "macro_recall": "the same of recall",
    "macro_accuracy": "the same of each class's binary accuracy (one class against the rest; true negatives "
                      "count, so it sits above accuracy)",
    "macro_f1": "the same of F1",
    "recovery": "mean accuracy over the recovery frames after each switch",
    "accuracy_referenced": "accuracy on superpixels with a reference label",
    "accuracy_unreferenced": "accuracy on superpixels without one",
}
HEADROOM_GLOSS = ("frozen: accuracy of Θ = 1; oracle: of the best fixed Θ fitted from the segment's ground truth; "
                  "headroom: oracle − frozen; loss oracle: of the Θ a local fit of the scenario's own loss reaches "
                  "from Θ = 1 (what a learner following the loss could reach)")


SIGNAL_GLOSS = ("reference area: share of the labelled area with a reference label (S_agree, Eq. 4.6); reference "
                "accuracy: share of that area whose reference is its ground truth; worst reference class: the one "
                "with the most wrong reference area, its accuracy and its share of the reference area; S_differ "
                "error: share of the area in the \"not class p\" sets (Eq. 4.7) whose ground truth is p; loss oracle "
                "/ headroom: (loss oracle − frozen) / (oracle − frozen), — below half a point of headroom; "
                "Spearman ρ: rank correlation of −loss and accuracy over Θs sampled between Θ = 1 and the oracle's "
                "(+1: a lower loss always means a higher accuracy; docs/oracle.md)")


def _overrides_label(overrides) -> str:
    return " [" + ",".join(f"{k}={v}" for k, v in sorted(overrides.items())) + "]" if overrides else ""


def _mean_interval(values) -> str:
    return format_interval(values, digits=4)


def _over_seeds(counts) -> str:
    """What a table's cells or a plot's curves hold over seeds: 'mean ± 95 % CI (t), n = 3 seeds', 'values,
    n = 2 seeds', or, when learners differ, the counts."""
    counts = sorted(set(counts))
    if len(counts) == 1:
        return interval_label(counts[0]) + " seeds"
    return f"mean ± 95 % CI (t) over n = {'/'.join(map(str, counts))} seeds (the values where n < {MIN_INTERVAL_VALUES})"


def summary_table(learners: dict, metrics, decisions: dict | None = None) -> str:
    """Markdown table: one row per learner, each metric's mean over seeds ± its 95 % CI (t) (the values
    themselves below three seeds, unpaired); with `decisions` ({label: Decision}) a last column "Δ vs frozen
    (paired)": the difference and its verdict ('baseline' on the frozen rows, '—' where no frozen run pairs)."""
    header = "| learner | seeds | " + " | ".join(metrics) + (" | Δ vs frozen (paired)" if decisions is not None else "")
    lines = [header + " |", "|" + "---|" * (len(metrics) + 2 + (decisions is not None))]
    for learner, runs in learners.items():
        cells = [_mean_interval([run[0].get(metric, np.nan) for run in runs]) for metric in metrics]
        if decisions is not None:
            cells.append(difference_cell(decisions[learner], digits=4) if learner in decisions else
                         "baseline" if runs[0][0]["learner"] == BASELINE else "—")
        lines.append(f"| {learner} | {len(runs)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def paired_notes(learners: dict, pairings: dict) -> list:
    """The report's notes on its paired column: what it holds, and the runs left out for want of a partner; or,
    with no frozen run, that there is no column."""
    if not any(runs[0][0]["learner"] == BASELINE for runs in learners.values()):
        return ["no frozen run here: no paired Δ vs frozen column (run `frozen` on the same seeds beside the "
                "learners to get one)"]
    metric = ranked_metric(next(iter(learners.values())))
    notes = [f"Δ vs frozen (paired): learner − frozen {metric} on the same worlds (runs paired by their run key "
             f"without the learner), {DIFFERENCE_LABEL} at δ = {DELTA:g}"
             + (f", Holm over the {len(pairings)} learners" if len(pairings) > 1 else "")
             + "; the level columns are over seeds, unpaired"]
    left = [f"{label}: {p.note()}" for label, p in pairings.items() if p.note()]
    if left:
        notes.append("left out of the pairing: " + "; ".join(left))
    return notes


def _segment_rows(oracles: dict) -> dict:
    """{segment label (with the env overrides): [that segment of each oracle file, by seed]}."""
    rows = defaultdict(list)
    for (_, overrides), oracle in sorted(oracles.items()):
        for segment in oracle["segments"]:
            rows[segment["name"] + _overrides_label(json.loads(overrides))].append(segment)
    return rows


def headroom_table(oracles: dict) -> str:
    """Markdown table: per segment, the accuracy of Θ = 1, the oracle and the loss oracle, and the headroom
    oracle − frozen (mean ± 95 % CI (t) over the oracle files' seeds, the values below three)."""
    lines = ["| segment | frames | seeds | frozen | oracle | headroom | loss oracle |", "|" + "---|" * 7]
    for label, segments in _segment_rows(oracles).items():
        frozen = np.array([s["frozen"]["accuracy"] for s in segments], dtype=np.float64)
        oracle = np.array([s["oracle"]["accuracy"] for s in segments], dtype=np.float64)
        local = [s["loss_oracle"]["accuracy"] for s in segments]
        cells = [_mean_interval(v) for v in (frozen, oracle, oracle - frozen, local)]
        lines.append(f"| {label} | {segments[0]['frames']} | {len(segments)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def signal_table(oracles: dict) -> str:
    """Markdown table: per segment, the signal quality the oracle files hold (docs/oracle.md "Signal quality"),
    mean ± 95 % CI (t) over their seeds (the values below three); "" when no file holds it (files written
    before it was computed)."""
    lines = ["| segment | seeds | reference area | reference accuracy | worst reference class: accuracy (share) "
             "| S_differ error | loss oracle / headroom | Spearman ρ |", "|" + "---|" * 8]
    for label, segments in _segment_rows(oracles).items():
        signals = [s["signal"] for s in segments if "signal" in s]
        if not signals:
            continue
        references = [s["references"] for s in signals]
        classes = references[0]["classes"]
        wrong = {name: np.mean([np.nan_to_num(r["classes"][name]["share"] * (1 - r["classes"][name]["accuracy"]))
                                for r in references]) for name in classes}
        worst = max(wrong, key=wrong.get)
        share = format_interval([r["classes"][worst]["share"] for r in references], digits=2)
        cells = [format_interval([r[key] for r in references], digits=3) for key in ("area_share", "accuracy")]
        cells.append(f"{worst}: {format_interval([r['classes'][worst]['accuracy'] for r in references], digits=3)} "
                     f"({share})" if wrong[worst] > 0 else "—")
        cells.append(format_interval([r["differ"]["error"] for r in references], digits=3))
        cells += [format_interval([s["headroom_share"] for s in signals], digits=2),
                  format_interval([s["ranking"]["spearman"] for s in signals], digits=2, signed=True)]
        lines.append(f"| {label} | {len(signals)} | " + " | ".join(cells) + " |")
    return "\n".join(lines) if len(lines) > 2 else ""


def frame_regret(oracle: dict, frames: dict) -> np.ndarray:
    """Oracle − learner accuracy on each scored frame of a run (NaN where either is missing)."""
    per_frame = oracle_frame_accuracy(oracle)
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
    whole stream (mean ± 95 % CI (t) over the seeds with an oracle file, the values below three); "" when no
    run has one."""
    names = [s["name"] for s in next(iter(oracles.values()))["segments"]]
    lines = ["| learner | seeds | " + " | ".join(names) + " | total |", "|" + "---|" * (len(names) + 3)]
    for learner, runs in learners.items():
        sums = np.array([[np.nansum(regret[frames["segment"] == name]) for name in names] + [np.nansum(regret)]
                         for (_, frames), regret in _regrets(runs, oracles)])
        if len(sums):
            lines.append(f"| {learner} | {len(sums)} | " + " | ".join(_mean_interval(c) for c in sums.T) + " |")
    return "\n".join(lines) if len(lines) > 2 else ""


def plot_regret(learners: dict, oracles: dict, switches, path, colours=None, segments=None):
    """Cumulative regret to the oracle over frames (mean over seeds ± the seeds' 95 % t band), one line per
    learner."""
    import matplotlib.pyplot as plt

    colours = colours or learner_colours(learners)
    fig, ax = plt.subplots(figsize=(11, 4))
    for learner, runs in learners.items():
        paired = _regrets(runs, oracles)
        if paired:
            frames = paired[0][0][1]["frame"]
            curves = [np.cumsum(np.nan_to_num(r)) for (_, f), r in paired if np.array_equal(f["frame"], frames)]
            seed_curves(ax, frames, curves, learner, colours[learner])
    frame_axis(ax, switches, segments)
    ax.set_ylabel("Σ (oracle − learner accuracy)")
    ax.set_title("Cumulative regret to the hindsight oracle "
                 f"({_over_seeds(len(_regrets(r, oracles)) for r in learners.values())})", fontsize=10)
    _save_plot(fig, ax, path)


def _seed_columns(runs, column):
    """The frames and each seed's values of a column (the seeds whose frames match the first seed's)."""
    frames = runs[0][1]["frame"]
    return frames, [run[1][column] for run in runs if np.array_equal(run[1]["frame"], frames)]


def plot_accuracy(learners: dict, switches, path, colours=None, segments=None):
    """Figure 4.2: overall accuracy per frame, and on superpixels with / without reference labels."""
    import matplotlib.pyplot as plt

    panels = (("accuracy", "overall"), ("accuracy_referenced", "with reference labels"),
              ("accuracy_unreferenced", "without reference labels"))
    colours = colours or learner_colours(learners)
    fig, axes = plt.subplots(len(panels), 1, figsize=(11, 8.5), sharex=True)
    for ax, (column, title) in zip(axes, panels):
        for learner, runs in learners.items():
            if column in runs[0][1]:
                seed_curves(ax, *_seed_columns(runs, column), learner, colours[learner])
        frame_axis(ax, switches, segments if ax is axes[0] else None)
        ax.set_ylim(0, 1.02)  # the seeds' band may reach past what an accuracy can be
        ax.set_ylabel("accuracy")
        ax.set_title(f"Per-frame accuracy, {title} ({_over_seeds(len(r) for r in learners.values())})", fontsize=10)
    axes[-1].set_xlabel("frame")
    _save_plot(fig, axes[0], path)


THETA_PANELS = (("unary", slice(0, N_CLASSES)), ("on-diagonal pairwise", slice(N_CLASSES, 2 * N_CLASSES)),
                ("off-diagonal pairwise", slice(2 * N_CLASSES, 3 * N_CLASSES)))


def plot_theta(learner: str, runs, switches, path, segments=None):
    """Figure 4.8: all 21 weights of Θ over time (first seed) in three panels, switches marked, and the frame
    from which a `partial` learner is frozen and every reset of the learner's state."""
    import matplotlib.pyplot as plt

    frames, columns = runs[0][1]["frame"], runs[0][1]
    fig, axes = plt.subplots(len(THETA_PANELS), 1, figsize=(11, 8.5), sharex=True)
    for ax, (title, part) in zip(axes, THETA_PANELS):
        for k, name in enumerate(CLASS_NAMES):
            ax.plot(frames, columns[f"theta_{part.start + k}"], label=name, linewidth=1, color=CLASS_LINE_COLOURS[k])
        frame_axis(ax, switches, segments if ax is axes[0] else None)
        _mark_learner_events(ax, learner, frames, columns, switches)
        ax.set_ylabel("θ")
        ax.set_title(f"{learner}: {title} weights θ[{part.start}..{part.stop - 1}] (seed {runs[0][0]['seed']})",
                     fontsize=10)
    axes[-1].set_xlabel("frame")
    _save_plot(fig, axes[0], path, legend_size=7)


def _mark_learner_events(ax, learner, frames, columns, switches):
    """A `partial` learner's freeze (its first switch) and each reset of the learner's state, as dotted lines."""
    if learner.split(":")[0] == "partial" and switches:
        mark_freeze(ax, switches[0])
    if "learner_resets" in columns:
        for frame in frames[1:][np.diff(columns["learner_resets"]) > 0]:
            ax.axvline(frame, color="#999999", linestyle=":", linewidth=0.8)
            ax.annotate("reset", (frame, 0.02), xycoords=("data", "axes fraction"), xytext=(2, 0),
                        textcoords="offset points", fontsize=7, color="#555555")


def plot_recovery(learners: dict, switches, recovery_frames, path, colours=None):
    """Figure 4.9: accuracy over the first frames after a switch, averaged over every switch and seed (each
    (seed, switch) pair one curve), with the 95 % t band over those curves."""
    import matplotlib.pyplot as plt

    colours = colours or learner_colours(learners)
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
        seed_curves(ax, offsets, curves, learner, colours[learner])
    ax.xaxis.set_major_locator(integer_ticks())
    ax.set_ylim(0, 1.02)  # the band may reach past what an accuracy can be
    ax.set_xlabel("frames after the switch")
    ax.set_ylabel("accuracy")
    counts = sorted({len(r) for r in learners.values()})
    ax.set_title(f"First {recovery_frames} frames after a switch: each curve over {len(switches)} switch(es) × "
                 f"{'/'.join(map(str, counts))} seed(s); "
                 f"{interval_label(len(switches) * counts[0]) if len(counts) == 1 else 'mean ± 95 % CI (t)'}",
                 fontsize=10)
    _save_plot(fig, ax, path)


def _save_plot(fig, legend_axes, path, legend_size=8):
    """The legend right of `legend_axes`, then the figure as a PNG written atomically (a report never leaves a
    half-written plot), and closed; cropped to what is drawn, so a long title or legend is never cut."""
    import matplotlib.pyplot as plt

    legend_axes.legend(fontsize=legend_size, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    with atomic_open(path) as handle:
        fig.savefig(handle, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)


def write_report(results_dir, metrics=None) -> str:
    """Write report.md and the plots into each scenario's folder; return the tables as Markdown."""
    import matplotlib

    matplotlib.use("Agg")
    results_dir = Path(results_dir)
    sections = []
    oracles = collect_oracles(results_dir)
    results = collect(results_dir)
    colours = learner_colours(sorted({label for learners in results.values() for label in learners}))
    for scenario, learners in sorted(results.items()):
        first = next(iter(learners.values()))[0][0]
        switches, recovery = first["switch_frames"], first["recovery_frames"]
        chosen = list(metrics or ["accuracy", "macro_precision", "macro_recall", "macro_accuracy", "macro_f1"]
                      + (["recovery"] if switches and "recovery" not in (metrics or []) else []))
        folder = results_dir / scenario
        pairings = frozen_pairings(learners)
        has_frozen = any(runs[0][0]["learner"] == BASELINE for runs in learners.values())
        table = summary_table(learners, chosen, frozen_decisions(pairings) if has_frozen else None)
        stand_ins = sorted({f"{s['segment']}: {s['stand_in']}" for runs in learners.values()
                            for run in runs for s in run[0].get("stand_ins", [])})
        notes = [f"switches at frames {switches}; recovery = mean accuracy over the {recovery} frames after each"
                 if switches else "no switch in this scenario"]
        if stand_ins:
            notes.append("KITTI drives absent, simulated stand-ins used: " + "; ".join(stand_ins))
        shortened = [f"{label.split(' [')[0]} = `{runs[0][0]['learner']}`" for label, runs in learners.items()
                     if not label.startswith(runs[0][0]["learner"])]
        if shortened:
            notes.append("learner specs (also in each run's JSON): " + "; ".join(dict.fromkeys(shortened)))
        notes.append("rows ranked by " + ("recovery" if switches else "accuracy") + "; " + "; ".join(
            f"{m}: {COLUMN_GLOSS[m]}" for m in chosen if m in COLUMN_GLOSS))
        notes += paired_notes(learners, pairings)
        plots = ["accuracy.png"]
        segments = segment_spans(next(iter(learners.values()))[0][1])
        plot_accuracy(learners, switches, folder / "accuracy.png", colours, segments)
        for learner, runs in learners.items():
            if any(np.ptp(runs[0][1][c]) > 0 for c in THETA_COLUMNS if c in runs[0][1]):
                name = f"theta_{learner_slug(learner)}.png"
                plot_theta(learner, runs, switches, folder / name, segments)
                plots.append(name)
        if switches:
            plot_recovery(learners, switches, recovery, folder / "recovery.png", colours)
            plots.append("recovery.png")
        caption = _over_seeds(len(r) for r in learners.values())
        section = f"## {scenario} ({caption})\n\n{table}\n\n" + "\n".join(f"- {n}" for n in notes) + "\n"
        if oracles.get(scenario):
            section += ("\n### Headroom: the hindsight oracle (best fixed Θ from ground truth, chosen on the frames "
                        "it is scored on), accuracy, " + _over_seeds([len(oracles[scenario])]) + "\n\n- " + HEADROOM_GLOSS + "\n\n" + headroom_table(oracles[scenario]) + "\n")
            signal = signal_table(oracles[scenario])
            if signal:
                section += "\n### Signal quality: the references and the loss against ground truth\n\n- " + SIGNAL_GLOSS + "\n\n" + signal + "\n"
            regret = regret_table(learners, oracles[scenario])
            if regret:
                section += ("\n### Regret to the oracle: Σ over frames of (oracle − learner accuracy), "
                            + _over_seeds(len(_regrets(r, oracles[scenario])) for r in learners.values()) + "\n\n") + regret + "\n"
                plot_regret(learners, oracles[scenario], switches, folder / "regret.png", colours, segments)
                plots.append("regret.png")
        write_text_atomic(folder / "report.md", section + "\n" + "\n".join(f"![{p}]({p})" for p in plots) + "\n")
        sections.append(section)
    return "\n".join(sections)
