"""The leaderboard beyond the thesis: every learner on the switch scenarios under each loss — recovery (mean
accuracy over the frames after each switch), final accuracy (mean over the stream's last frames) and regret
to the hindsight oracle (Σ over frames of oracle − learner accuracy), mean ± 95 % CI (t) over worlds (unpaired)
— each learner's recovery against the frozen Θ's paired by world with its verdict (Holm over the learners of a
scenario and loss), and the plain sentence that says which verdicts are decided, against the oracle's headroom."""
from __future__ import annotations

import numpy as np

from cqp_env.runs.report import frame_regret
from cqp_env.core.metrics import interval_label
from cqp_env.core.paired import DIFFERENCE_LABEL, decide_family, decided_count, difference_cell, verdict_phrase
from cqp_env.reproduce.cells import (DELTA, cell, decision_of, difference_entry, finite_differences, interval_entry,
                                     paired_runs, plain)
from cqp_env.reproduce.chapter4.items import cells_decided

BASELINE = "frozen"
VS_FROZEN = "recovery_vs_frozen"  # a learner entry's paired difference to the frozen Θ (cells.difference_entry)


def learner_entry(runs, oracles, final_frames: int) -> dict:
    """One learner's row: recovery, final accuracy and regret per world, with means and intervals."""
    recovery = [float(summary.get("recovery", np.nan)) for summary, _ in runs]
    final = [float(np.nanmean(frames["accuracy"][-final_frames:])) for _, frames in runs]
    regret = [float(np.nansum(frame_regret(oracle, frames))) for (_, frames), oracle in zip(runs, oracles)]
    entry = {}
    for name, values in (("recovery", recovery), ("final_accuracy", final), ("regret", regret)):
        entry[name], entry[f"{name}_interval"] = interval_entry(values)
        entry[f"{name}_per_seed"] = plain(values)
    return entry


def headroom(oracles) -> list:
    """The oracle's headroom over Θ = 1 on the last segment (after the last switch), per world."""
    return [o["segments"][-1]["oracle"]["accuracy"] - o["segments"][-1]["frozen"]["accuracy"] for o in oracles]


def leaderboard(board_runs: dict, board_oracles: dict, final_frames: int) -> dict:
    """{scenario: {"headroom", "losses": {loss: {learner: entry}}, "verdict": {loss: sentence}}}."""
    result = {}
    for scenario, by_loss in board_runs.items():
        oracles = board_oracles[scenario]
        per_world = headroom(oracles)
        room = interval_entry(per_world)
        entry = {"headroom": room, "headroom_per_seed": plain(per_world), "losses": {}, "verdict": {}, "decided": {}}
        for loss, by_learner in by_loss.items():
            rows = {name: learner_entry(runs, oracles, final_frames) for name, runs in by_learner.items()}
            for name, difference in against_frozen(by_learner).items():
                rows[name][VS_FROZEN] = difference
            entry["losses"][loss] = dict(sorted(rows.items(), key=lambda kv: (-_value(kv[1]["recovery"]), kv[0])))
            entry["verdict"][loss] = verdict_sentence(rows, room[0], f"Under the {loss} loss")
            entry["decided"][loss] = cells_decided(r[VS_FROZEN] for r in rows.values() if VS_FROZEN in r)
        result[scenario] = entry
    return result


def against_frozen(by_learner: dict) -> dict:
    """{learner: difference entry} of every learner's recovery − the frozen Θ's, paired by run key, the verdicts
    one family under Holm; {} when the frozen Θ did not run."""
    if BASELINE not in by_learner:
        return {}
    pairings = {name: paired_runs(by_learner[BASELINE], runs, lambda run: run[0].get("recovery", np.nan))
                for name, runs in by_learner.items() if name != BASELINE}
    decisions = decide_family({name: finite_differences(p) for name, p in pairings.items()}, delta=DELTA)
    return {name: difference_entry(p, decisions[name]) for name, p in pairings.items()}


def verdict_sentence(rows: dict, room, context: str = "") -> str:
    """Which learners' recovery is decided against the frozen Θ's and which way, each with its paired interval, and
    the share of the oracle's headroom (`room`, None: unknown) the largest decided gain takes."""
    judged = {name: decision_of(r[VS_FROZEN]) for name, r in rows.items() if VS_FROZEN in r}
    lead = f"{context + ', ' if context else ''}"
    if not judged:
        return lead + "the frozen Θ did not run, so no learner is judged against it."
    decided = {n: d for n, d in sorted(judged.items(), key=lambda kv: -kv[1].mean) if d.decided}
    family = f", Holm over {len(judged)} learners" if len(judged) > 1 else ""
    words = [f"{lead}against the frozen Θ (recovery, paired by world, δ = {100 * DELTA:g} point{family}) "
             f"{decided_count(d.verdict for d in judged.values())}"]
    words.append(": " + "; ".join(f"{n} {verdict_phrase(d)}" for n, d in decided.items()) if decided else "")
    words.append(". ")
    gains = [d.mean for d in decided.values() if d.verdict == "better"]
    if room is None or not np.isfinite(room):
        words.append("The oracle was not run, so the headroom is unknown.")
    elif gains and room > 0:
        words.append(f"The hindsight oracle's fixed Θ is {100 * room:.1f} points above the frozen Θ after the switch; "
                     f"the largest decided gain takes {max(gains) / room:.0%} of that headroom.")
    else:
        words.append(f"The hindsight oracle's headroom over the frozen Θ after the switch is {100 * room:+.1f} points.")
    return "".join(words)


def _value(value) -> float:
    return -np.inf if value is None or not np.isfinite(value) else float(value)


def winner_sentence(recovery: dict, room, context: str = "") -> str:
    """Who recovered best after the switch, by how much over the runner-up and the frozen Θ, against the oracle's
    headroom over the frozen Θ (`room`; None: the oracle was not run)."""
    ranked = sorted(recovery, key=lambda n: (-_value(recovery[n]), n))  # ties by name, as report tables rank
    best = ranked[0]
    words = [f"{context + ', ' if context else ''}{best} recovered best "
             f"({recovery[best]:.3f} mean accuracy after the switch"]
    if len(ranked) > 1:
        margin = 100 * (recovery[best] - recovery[ranked[1]])
        words.append(f", tied with {ranked[1]}" if margin < 0.05 else f", {margin:.1f} points ahead of {ranked[1]}")
    if "frozen" in recovery and "frozen" not in ranked[:2]:
        words.append(f", {100 * (recovery[best] - recovery['frozen']):+.1f} against the frozen Θ")
    words.append(")")
    if room is None:
        words.append("; the oracle was not run, so the headroom is unknown.")
    elif "frozen" in recovery and room > 0:
        taken = (recovery[best] - recovery["frozen"]) / room
        words.append(f"; the hindsight oracle's fixed Θ is {100 * room:.1f} points above the frozen Θ after the "
                     f"switch, so the winner took {taken:.0%} of that headroom"
                     + (" (more than all: a Θ that moves can beat the best fixed one)." if taken > 1 else "."))
    else:
        words.append(f"; the hindsight oracle's headroom over the frozen Θ after the switch is {100 * room:+.1f} points.")
    return "".join(words)


def _difference_cell(row: dict) -> str:
    """A learner's paired recovery difference to the frozen Θ with its verdict ('baseline' for frozen itself)."""
    return difference_cell(decision_of(row[VS_FROZEN])) if VS_FROZEN in row else "—"


def leaderboard_markdown(board: dict, about: str) -> str:
    """One table per scenario: learners by recovery under each loss (levels over worlds, unpaired), their paired
    difference to the frozen Θ with its verdict, the oracle's headroom, the verdicts' sentences; and how many of
    the paired cells are decided."""
    differences = [r[VS_FROZEN] for entry in board.values() for rows in entry["losses"].values()
                   for r in rows.values() if VS_FROZEN in r]
    parts = [about, f"Δ vs frozen: recovery − the frozen Θ's, {DIFFERENCE_LABEL} by world, δ = {DELTA:g}, Holm over "
             f"the learners of each scenario and loss; {cells_decided(differences)} over every table below."]
    for scenario, entry in board.items():
        losses = list(entry["losses"])
        worlds = len(next(iter(entry["losses"][losses[0]].values()))["recovery_per_seed"])
        parts.append(f"### {scenario} (oracle headroom after the switch {cell(entry['headroom_per_seed'])}; every level "
                     f"{interval_label(worlds)} worlds, unpaired; Δ paired by world)")
        heads = ("recovery", "final accuracy", "regret", "Δ recovery vs frozen (paired)")
        lines = ["| learner | " + " | ".join(f"{h} ({loss})" for loss in losses for h in heads) + " |",
                 "|---|" + "---|" * (len(heads) * len(losses))]
        for learner in entry["losses"][losses[0]]:
            cells = []
            for loss in losses:
                r = entry["losses"][loss].get(learner)
                cells += ["—"] * len(heads) if r is None else [
                    *(cell(r[f"{k}_per_seed"]) for k in ("recovery", "final_accuracy", "regret")),
                    "baseline" if learner == BASELINE else _difference_cell(r)]
            lines.append(f"| {learner} | " + " | ".join(cells) + " |")
        parts.append("\n".join(lines))
        parts.append(" ".join(entry["verdict"].values()))
    return "\n\n".join(parts)
