"""Chapter 4's tables and figure data from finished runs: each item as a JSON-ready dict, means and Student-t
95 % intervals over run seeds (one evaluation world each, unpaired), differences of two learners paired by
run key with their verdict (reproduce.cells.paired_runs, core.paired.decide at δ = 0.01), and one sentence on
agreement with the thesis.

`runs` below are lists of (summary, per-frame columns) in run-seed order (chapter4_runs.read_runs).
"""
from __future__ import annotations

import numpy as np

from cqp_env.core.classes import N_CLASSES
from cqp_env.core.metrics import interval_label
from cqp_env.oracle import oracle_frame_accuracy
from cqp_env.core.paired import decided_count
from cqp_env.reproduce.cells import (MACRO, TABLE_CLASSES, cell, difference_entry, interval_entry, paired_runs,
                                     plain)
from cqp_env.reproduce.chapter4.thesis import TABLE_4_2, TABLE_4_3
from cqp_env.runs.plot_style import segment_spans

TABLE_KEYS = {**MACRO, "pixel_accuracy": "accuracy"}  # Table 4.2's four, plus overall accuracy (the oracle's)
THETA_SHOWN = tuple(range(2 * N_CLASSES))  # Figure 4.8: unary[0..6] and on_diag[0..6]


def row(runs, keys: dict) -> dict:
    """{name: mean, name_interval: half-width, per_seed: {name: [...]}} of summary `keys` over the runs."""
    result, per_seed = {}, {}
    for name, key in keys.items():
        values = [float(summary.get(key, np.nan)) for summary, _ in runs]
        result[name], result[f"{name}_interval"] = interval_entry(values)
        per_seed[name] = plain(values)
    result["per_seed"] = per_seed
    return result


def paired(a_runs, b_runs, key: str, column: bool = False) -> dict:
    """b − a for summary `key` (or, with `column`, its mean over frames), paired by run key: mean and interval
    over worlds, the per-world differences and the verdict (cells.difference_entry)."""
    def value(run):
        return float(np.nanmean(run[1][key])) if column else float(run[0].get(key, np.nan))

    return difference_entry(paired_runs(a_runs, b_runs, value))


def oracle_row(oracles, segment: int | None = None) -> dict:
    """The oracle's (and Θ = 1's) accuracy and macro F1 over worlds: one segment, or frame-weighted over all."""
    def pick(oracle, which, key):
        chosen = oracle["segments"] if segment is None else [oracle["segments"][segment]]
        return float(np.average([s[which][key] for s in chosen], weights=[s["frames"] for s in chosen]))

    values = {f"{which}_{key}": [pick(o, which, key) for o in oracles]
              for which in ("oracle", "frozen", "loss_oracle") for key in ("accuracy", "macro_f1")}
    values["headroom"] = [pick(o, "oracle", "accuracy") - pick(o, "frozen", "accuracy") for o in oracles]
    result = {}
    for name, per_seed in values.items():
        result[name], result[f"{name}_interval"] = interval_entry(per_seed)
    result["per_seed"] = {name: plain(per_seed) for name, per_seed in values.items()}
    return result


def curves_entry(x, curves, axis: str = "frames") -> dict:
    """Per point of `x` (named `axis`), the mean over worlds and its interval, and each world's curve
    (`per_seed`, what the figures draw the band from, or draw themselves below three worlds)."""
    curves = np.atleast_2d(np.asarray(curves, dtype=np.float64))
    pairs = [interval_entry(column) for column in curves.T]
    return {axis: [int(v) for v in x], "mean": [p[0] for p in pairs], "interval": [p[1] for p in pairs],
            "per_seed": [plain(curve) for curve in curves]}


def band(runs, column: str) -> dict:
    """Per frame, the mean over worlds of a per-frame column, its interval and each world's values (frames of
    the first run)."""
    frames = runs[0][1]["frame"]
    return curves_entry(frames, [frames_of[column] if column in frames_of else np.full(len(frames), np.nan)
                                 for _, frames_of in runs])


def stream_axis(runs) -> dict:
    """What a figure over a scenario's frames marks: its switches and its segments' names and frames (first run)."""
    summary, frames = runs[0]
    return {"switches": [int(s) for s in summary.get("switch_frames") or []],
            "segments": [list(span) for span in segment_spans(frames)]}


def table_4_2(drive_runs: dict, drive_oracles: dict, losses) -> dict:
    """Table 4.2: per drive and loss, fixed against online (macro scores), the paired gain, the oracle row."""
    drives = {}
    for drive, by_loss in drive_runs.items():
        entry = {"losses": {}, "oracle": oracle_row(drive_oracles[drive]),
                 "thesis": {k: {"fixed": v[0], "online": v[1], "gain": v[1] - v[0]} for k, v in TABLE_4_2.get(drive, {}).items()}}
        for loss in losses:
            fixed, online = by_loss[loss]["fixed"], by_loss[loss]["online"]
            entry["losses"][loss] = {"fixed": row(fixed, TABLE_KEYS), "online": row(online, TABLE_KEYS),
                                     "gain": {name: paired(fixed, online, key) for name, key in TABLE_KEYS.items()}}
        drives[drive] = entry
    return {"drives": drives, "agreement": agreement_4_2(drives, losses)}


def agreement_4_2(drives: dict, losses) -> str:
    """Table 4.2's sentence: the F1 gain of online over fixed per drive, against the thesis's +2.3 to +5.3."""
    words, agree = [], True
    for loss in losses:
        gains = {d: e["losses"][loss]["gain"]["f1"] for d, e in drives.items()}
        agree = agree and all(g["verdict"] == "better" for g in gains.values())
        cells = ", ".join(f"{d} {_points(g['difference'])} ({g['verdict']})" for d, g in gains.items())
        words.append(f"under the {loss} loss online − fixed F1 (paired by world, δ = 1 point) is {cells} points, "
                     + cells_decided(gains.values()))
    thesis = [TABLE_4_2[d]["f1"][1] - TABLE_4_2[d]["f1"][0] for d in drives if d in TABLE_4_2]
    span = f"{_points(min(thesis))} to {_points(max(thesis))}" if thesis else "n/a"
    return (f"The thesis's online CQP gained {span} F1 points on every drive; here " + "; ".join(words) + ". "
            + ("This agrees with the thesis." if agree else "This does not reproduce the thesis's consistent gain."))


def cells_decided(entries) -> str:
    """'3 of 8 decided (2 better, 1 worse)' over some difference entries (cells.difference_entry)."""
    return decided_count(e["verdict"] for e in entries)


def _points(value) -> str:
    return "n/a" if value is None else f"{100 * value:+.1f}"


def table_4_3(losses_runs: dict) -> dict:
    """Table 4.3: drive_0093 per class, fixed against online under each loss, the thesis's beside."""
    classes = {}
    for name in TABLE_CLASSES:
        keys = {m: f"{m}[{name}]" for m in MACRO}
        entry = {"losses": {}, "thesis": {m: {"fixed": v[0], "online": v[1]} for m, v in TABLE_4_3[name].items()}}
        for loss, pair in losses_runs.items():
            entry["losses"][loss] = {"fixed": row(pair["fixed"], keys), "online": row(pair["online"], keys),
                                     "gain": {m: paired(pair["fixed"], pair["online"], k) for m, k in keys.items()}}
        classes[name] = entry
    return {"classes": classes, "agreement": agreement_4_3(classes, list(losses_runs))}


def agreement_4_3(classes: dict, losses) -> str:
    """Table 4.3's sentence: on how many classes online raises F1, against the thesis's six of six."""
    words = []
    for loss in losses:
        gains = {n: e["losses"][loss]["gain"]["f1"] for n, e in classes.items()}
        up = [n for n, g in gains.items() if g["difference"] is not None and g["difference"] > 0]
        better = [n for n, g in gains.items() if g["verdict"] == "better"]
        words.append(f"under the {loss} loss online raises the mean F1 of {len(up)} of {len(gains)} classes "
                     f"({', '.join(up) or 'none'}), paired by world {cells_decided(gains.values())}"
                     + (f": better on {', '.join(better)}" if better else ""))
    thesis_up = sum(v["f1"][1] > v["f1"][0] for v in TABLE_4_3.values())
    return f"The thesis's online CQP raised F1 on {thesis_up} of {len(TABLE_4_3)} classes of drive_0093; here " + \
        "; ".join(words) + "."


def figure_4_2(losses_runs: dict, oracles) -> dict:
    """Figure 4.2: per-frame accuracy overall, with and without reference labels, fixed and online, per loss."""
    columns = ("accuracy", "accuracy_referenced", "accuracy_unreferenced")
    data = {"losses": {}, "oracle": _oracle_band(oracles),
            **stream_axis(next(iter(losses_runs.values()))["fixed"])}
    for loss, pair in losses_runs.items():
        data["losses"][loss] = {
            learner: {c: band(runs, c) for c in columns} for learner, runs in pair.items()}
        data["losses"][loss]["gap"] = {learner: paired_columns(runs, "accuracy_unreferenced", "accuracy_referenced")
                                       for learner, runs in pair.items()}
        data["losses"][loss]["online_gain"] = {c: paired(pair["fixed"], pair["online"], c, column=True) for c in columns}
    words = []
    for loss, entry in data["losses"].items():
        gap, gain = entry["gap"]["online"], entry["online_gain"]
        words.append(f"under the {loss} loss, referenced − unreferenced accuracy (online) is "
                     f"{_points_cell(gap['per_seed'])} and online − fixed "
                     f"accuracy is {_points_cell(gain['accuracy']['per_seed'])} ({gain['accuracy']['verdict']}) "
                     f"overall, {_points(gain['accuracy_unreferenced']['difference'])} on unreferenced superpixels")
    data["agreement"] = ("The thesis finds referenced superpixels a little more accurate than the rest and online "
                         "above fixed on both; here " + "; ".join(words) + ".")
    return data


def _points_cell(per_seed) -> str:
    """Per-world differences in points (×100) as `format_interval` prints them, with what they are over."""
    values = [np.nan if v is None else 100 * v for v in per_seed]
    n = int(np.isfinite(values).sum())
    return f"{cell(values, 1, signed=True)} points ({interval_label(n)} worlds)" if n else "n/a"


def paired_columns(runs, a: str, b: str) -> dict:
    """Mean and interval over worlds of the per-run mean over frames of column b − column a."""
    differences = [float(np.nanmean(frames[b]) - np.nanmean(frames[a])) if a in frames and b in frames else np.nan
                   for _, frames in runs]
    mean, half = interval_entry(differences)
    return {"difference": mean, "interval": half, "per_seed": plain(differences)}


def _oracle_band(oracles) -> dict:
    """The oracle Θ's per-frame accuracy over the whole stream, over worlds."""
    stacked = np.vstack([oracle_frame_accuracy(o) for o in oracles])
    return curves_entry(range(stacked.shape[1]), stacked)


def relative_accuracy(fixed, online) -> dict:
    """Figure 4.6's series: per frame, online − fixed accuracy, mean and interval over worlds; and per world the
    mean over frames, the share of frames above zero and the interval of the per-world means."""
    per_world = np.vstack([b[1]["accuracy"] - a[1]["accuracy"] for a, b in zip(fixed, online)])
    world_means = [float(np.nanmean(w)) for w in per_world]
    mean, half = interval_entry(world_means)
    finite = per_world[np.isfinite(per_world)]
    return {**curves_entry(fixed[0][1]["frame"], per_world), **stream_axis(fixed),
            "world_means": plain(world_means), "mean_gain": mean, "mean_gain_interval": half,
            "positive_share": float(np.mean(finite > 0)) if finite.size else None}


def figure_4_6(drive_runs: dict, losses) -> dict:
    """Figure 4.6: relative accuracy online − fixed per drive and loss."""
    drives = {d: {loss: relative_accuracy(by_loss[loss]["fixed"], by_loss[loss]["online"]) for loss in losses}
              for d, by_loss in drive_runs.items()}
    words = []
    for loss in losses:
        cells = ", ".join(f"{d} {_points(v[loss]['mean_gain'])} ({_share(v[loss]['positive_share'])} of frames > 0)"
                          for d, v in drives.items())
        words.append(f"under the {loss} loss {cells}")
    return {"drives": drives, "agreement": "The thesis's relative accuracy is positive in almost all frames; here "
            "the mean over frames and worlds is " + "; ".join(words) + "."}


def _share(value) -> str:
    return "n/a" if value is None else f"{value:.0%}"


def theta_steps(runs, switch: int, window: int) -> dict:
    """Mean ‖Θ_t − Θ_{t−1}‖₁ per frame over the `window` frames before and after the switch, over worlds."""
    before, after = [], []
    for _, frames in runs:
        theta = np.vstack([frames[f"theta_{i}"] for i in range(3 * N_CLASSES)]).T
        steps = np.abs(np.diff(theta, axis=0)).sum(axis=1)  # steps[t-1]: from frame t-1 to t
        index = frames["frame"][1:].astype(int)
        before.append(float(np.mean(steps[(index > switch - window) & (index < switch)])) if switch > 1 else np.nan)
        after.append(float(np.mean(steps[(index >= switch) & (index < switch + window)])))
    return {"before": interval_entry(before), "after": interval_entry(after),
            "per_seed": {"before": plain(before), "after": plain(after)}}


def figure_4_8(losses_runs: dict, switch: int, window: int) -> dict:
    """Figure 4.8: the online learner's unary and on-diagonal Θ across the switch (mean over worlds), and how
    far Θ moves per frame before and after it."""
    data = {"switch": switch, "window": window, "losses": {}, **stream_axis(next(iter(losses_runs.values())))}
    for loss, runs in losses_runs.items():
        data["losses"][loss] = {"theta": {f"theta_{i}": band(runs, f"theta_{i}") for i in THETA_SHOWN},
                                "first_world": {f"theta_{i}": runs[0][1][f"theta_{i}"].tolist() for i in THETA_SHOWN},
                                "steps": theta_steps(runs, switch, window)}
    words = []
    for loss, entry in data["losses"].items():
        steps = entry["steps"]["per_seed"]
        words.append(f"under the {loss} loss Θ moves {cell(steps['after'])} (L1) per frame in the {window} frames "
                     f"after the switch against {cell(steps['before'])} before "
                     f"({interval_label(len(steps['after']))} worlds)")
    data["agreement"] = "The thesis's Θ jumps at the switch and settles; here " + "; ".join(words) + "."
    return data


def _num(value) -> str:
    return "n/a" if value is None or not np.isfinite(value) else f"{value:.3g}"


def recovery_curve(runs, switch: int, length: int) -> dict:
    """Accuracy at 0..length−1 frames after the switch, mean and interval over worlds."""
    curves = []
    for _, frames in runs:
        curve = np.full(length, np.nan)
        chosen = (frames["frame"] >= switch) & (frames["frame"] < switch + length)
        curve[(frames["frame"][chosen] - switch).astype(int)] = frames["accuracy"][chosen]
        curves.append(curve)
    return curves_entry(range(length), curves, "offsets")


def figure_4_9(losses_runs: dict, oracles, switch: int, length: int) -> dict:
    """Figure 4.9: fixed, partial and online over the first frames after the switch, recovery per world and the
    paired differences; the oracle's Θ on the same frames."""
    oracle = np.vstack([oracle_frame_accuracy(o)[switch:switch + length] for o in oracles])
    recovery = np.nanmean(oracle, axis=1)
    data = {"switch": switch, "frames_after": length, "losses": {},
            "oracle": {**curves_entry(range(length), oracle, "offsets"), "recovery": interval_entry(recovery),
                       "recovery_per_seed": plain(recovery)}}
    for loss, by_learner in losses_runs.items():
        entry = {"curves": {n: recovery_curve(r, switch, length) for n, r in by_learner.items()},
                 "recovery": {n: row(r, {"recovery": "recovery"}) for n, r in by_learner.items()}}
        entry["differences"] = {f"{b}-{a}": paired(by_learner[a], by_learner[b], "recovery")
                                for a, b in (("fixed", "online"), ("partial", "online"), ("fixed", "partial"))}
        data["losses"][loss] = entry
    words = []
    for loss, entry in data["losses"].items():
        d = entry["differences"]
        words.append(f"under the {loss} loss online − fixed recovery is {_points_cell(d['online-fixed']['per_seed'])} "
                     f"({d['online-fixed']['verdict']}) and online − partial "
                     f"{_points_cell(d['online-partial']['per_seed'])} ({d['online-partial']['verdict']})")
    data["agreement"] = ("The thesis finds online > partial > fixed after the switch; here " + "; ".join(words)
                         + f"; the oracle's fixed Θ reaches {_num(data['oracle']['recovery'][0])}.")
    return data


def figure_4_10(b_runs: dict, fixed_runs: dict, oracles) -> dict:
    """Figure 4.10: the online learner's accuracy and macro F1 for each B, per loss, beside fixed and the oracle."""
    keys = {"accuracy": "accuracy", "macro_f1": "macro_f1"}
    data = {"losses": {loss: {"B": {str(b): row(runs, keys) for b, runs in by_b.items()},
                              "fixed": row(fixed_runs[loss], keys)} for loss, by_b in b_runs.items()},
            "oracle": oracle_row(oracles)}
    words = []
    for loss, entry in data["losses"].items():
        f1 = {b: r["macro_f1"] for b, r in entry["B"].items()}
        large = [v for b, v in f1.items() if int(b) >= 10 and v is not None]
        spread = (f" (spread over B ≥ 10: {100 * (max(large) - min(large)):.1f} points)" if len(large) > 1
                  else " (one B ≥ 10 ran: no spread to measure)")
        words.append(f"under the {loss} loss F1 is " + ", ".join(f"{_num(v)} at B = {b}" for b, v in f1.items())
                     + spread)
    data["agreement"] = "The thesis finds the quality stable for B ≥ 10; here " + "; ".join(words) + "."
    return data

