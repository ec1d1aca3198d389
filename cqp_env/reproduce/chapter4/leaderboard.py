"""The leaderboard beyond the thesis: every learner on the switch scenarios under each loss — recovery (mean
accuracy over the frames after each switch), final accuracy (mean over the stream's last frames) and regret
to the hindsight oracle (Σ over frames of oracle − learner accuracy), mean ± 95 % CI (t) over worlds —
and the plain sentence that says who won, by how much, against the oracle's headroom."""
from __future__ import annotations

import numpy as np

from cqp_env.runs.report import frame_regret
from cqp_env.core.metrics import interval_label
from cqp_env.reproduce.cells import cell, interval_entry, plain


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
        entry = {"headroom": room, "headroom_per_seed": plain(per_world), "losses": {}, "verdict": {}}
        for loss, by_learner in by_loss.items():
            rows = {name: learner_entry(runs, oracles, final_frames) for name, runs in by_learner.items()}
            entry["losses"][loss] = dict(sorted(rows.items(), key=lambda kv: (-_value(kv[1]["recovery"]), kv[0])))
            entry["verdict"][loss] = winner_sentence({n: r["recovery"] for n, r in rows.items()}, room[0],
                                                     f"Under the {loss} loss")
        result[scenario] = entry
    return result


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


def leaderboard_markdown(board: dict, about: str) -> str:
    """One table per scenario: learners by recovery under each loss, the oracle's headroom, the verdicts."""
    parts = [about]
    for scenario, entry in board.items():
        losses = list(entry["losses"])
        worlds = len(next(iter(entry["losses"][losses[0]].values()))["recovery_per_seed"])
        parts.append(f"### {scenario} (oracle headroom after the switch {cell(entry['headroom_per_seed'])}; every cell "
                     f"{interval_label(worlds)} worlds)")
        lines = ["| learner | " + " | ".join(f"{h} ({loss})" for loss in losses
                                             for h in ("recovery", "final accuracy", "regret")) + " |",
                 "|---|" + "---|" * (3 * len(losses))]
        for learner in entry["losses"][losses[0]]:
            cells = []
            for loss in losses:
                r = entry["losses"][loss].get(learner)
                cells += ["—"] * 3 if r is None else [cell(r[f"{k}_per_seed"])
                                                      for k in ("recovery", "final_accuracy", "regret")]
            lines.append(f"| {learner} | " + " | ".join(cells) + " |")
        parts.append("\n".join(lines))
        parts.append(" ".join(entry["verdict"].values()))
    return "\n\n".join(parts)
