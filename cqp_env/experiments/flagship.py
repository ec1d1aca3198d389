"""The flagship switch's three questions from finished runs and oracle files: is there headroom after the switch,
does the loss point towards it, do the learners take it? (docs/domain_shift.md, "The flagship switch")

It runs the switch (scenarios/drive_0093_to_0071.yaml cut to `frames` per segment) on evaluation worlds under
each loss, every learner at the spec `cqp-env tune-learners` chose for it under that loss, and fits the oracle,
with `cqp-env run` and `cqp-env oracle` (resumable: finished runs and oracle files are kept); then, over the
recovery window after the switch (the frames the report's `recovery` averages), it gives the frozen Θ, the
hindsight oracle and the loss oracle, and for each learner its recovery, its gain over the frozen Θ paired by run
key with its verdict (core.paired: δ = 0.01, Holm over the learners of a loss) and the share of the oracle's
headroom that gain is. Every level is the mean ± 95 % CI (t) over seeds (the values below three), unpaired.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from cqp_env.core.metrics import format_interval, interval_label
from cqp_env.core.paired import (DIFFERENCE_LABEL, Decision, decide_family, decided_count, difference_cell,
                                 pair_runs)
from cqp_env.core.storage import write_text_atomic
from cqp_env.experiments.product import cqp_env_command
from cqp_env.oracle import oracle_frame_accuracy
from cqp_env.runs.learner_specs import tuned_specs
from cqp_env.runs.report import collect, collect_oracles
from cqp_env.scenarios import derived_mapping, scenario_path

SUMMARY = "the drive_0093 → drive_0071 switch: headroom, the loss oracle, every tuned learner's paired gain"
PAGE = "docs/domain_shift.md"
DELTA = 0.01  # one point of recovery: what a verdict calls equivalent
WORLDS = "evaluation"  # of scenarios.WORLD_RANGES: every reported result is on evaluation worlds (docs/design.md)
PARAMETERS = {
    "full": {"scenario": "drive_0093_to_0071", "frames": 60, "seeds": [0, 1, 2, 3, 4], "worlds": WORLDS,
             "losses": ["thesis", "tuned"], "learners": None, "oracle_budget": []},
    "quick": {"scenario": "drive_0093_to_0071", "frames": 3, "seeds": [0], "worlds": WORLDS, "losses": ["thesis"],
              "learners": ["adagrad"], "oracle_budget": ["steps=5", "restarts=0", "fit_frames=2", "batch=2"]},
}


def run(parameters: dict, workdir: Path) -> dict:
    """{"parameters", "losses": {loss: loss_summary}} of the switch run into `workdir` (resumed where it stopped)."""
    p = parameters
    folders = run_flagship(workdir, p["frames"], p["seeds"], p["losses"], scenario_path(p["scenario"]), p["worlds"],
                           p["learners"], [f"--budget={b}" for b in p["oracle_budget"]])
    return {"parameters": parameters, "losses": {loss: loss_summary(folder) for loss, folder in folders.items()}}


def blocks(data: dict) -> dict:
    """The headroom and learners' tables of every loss."""
    return {"tables": markdown(data["losses"])}


def run_flagship(out, frames: int, seeds, losses, switch, worlds=WORLDS, names=None, oracle_options=()) -> dict:
    """Run every learner (those of `names` only, when given) and fit the oracle on the switch cut to `frames` per
    segment, one folder per loss (OUT/<loss>); returns {loss: folder}. Each step resumes what an interrupted call
    left."""
    out = Path(out)
    mapping = derived_mapping(switch, name=f"flagship_{frames}")
    for segment in mapping["segments"]:
        segment["frames"] = frames
    scenario = write_text_atomic(out / f"flagship_{frames}.yaml", yaml.safe_dump(mapping, sort_keys=False))
    common = ["--worlds", worlds, "--seeds", *map(str, seeds), "--cache", str(out / ".cache")]
    folders = {}
    for loss in losses:
        folder = folders[loss] = out / loss
        learners = ["frozen", *(spec for name, spec in tuned_specs(loss).items() if names is None or name in names)]
        for command in (["run", str(scenario), "--learners", *learners], ["oracle", str(scenario), *oracle_options]):
            cqp_env_command([*command, *common, "--set", f"loss={loss}", "--out", str(folder)])
    return folders


def window(summary) -> slice:
    """The recovery frames after the (first) switch of a run."""
    switch = summary["switch_frames"][0]
    return slice(switch, switch + summary["recovery_frames"])


def oracle_window(oracle, frames: slice) -> dict:
    """Mean frozen, oracle and loss-oracle accuracy of one oracle file over the given stream frames."""
    return {name: float(np.nanmean(oracle_frame_accuracy(oracle, name)[frames]))
            for name in ("frozen", "oracle", "loss_oracle")}


def gains(learners: dict, frozen_label: str, seeds) -> dict:
    """{label: (Pairing, Decision)} of every learner's recovery against the frozen Θ's on `seeds`, paired by run key,
    the learners one family under Holm."""
    def summaries(label):
        return [run[0] for run in learners[label] if run[0]["seed"] in seeds]

    pairings = {label: pair_runs(summaries(label), summaries(frozen_label), lambda s: s["recovery"])
                for label in learners if label != frozen_label}
    decisions = decide_family({label: p.differences for label, p in pairings.items()}, delta=DELTA)
    return {label: (pairings[label], decisions[label]) for label in pairings}


def loss_summary(results_dir) -> dict:
    """{"loss", "seeds", "frozen", "oracle", "loss_oracle", "learners": {label: {"recovery", "gain", "share",
    "decision"}}} of one folder, per seed (the seeds every learner and the oracle share; "gain" paired by run key,
    "decision" its verdict, absent for the frozen Θ); "loss" is the runs' `--set loss=`."""
    (scenario, learners), = collect(results_dir).items()
    losses = {(run[0].get("env_overrides") or {}).get("loss", "default") for runs in learners.values() for run in runs}
    oracles = {seed: oracle for (seed, _), oracle in collect_oracles(results_dir)[scenario].items()}
    seeds = sorted(set(oracles).intersection(*({run[0]["seed"] for run in runs} for runs in learners.values())))
    if not seeds:
        raise ValueError(f"{results_dir}: no seed has both runs and an oracle file")
    frames = window(next(iter(learners.values()))[0][0])
    base = [oracle_window(oracles[seed], frames) for seed in seeds]
    out = {name: [b[name] for b in base] for name in ("frozen", "oracle", "loss_oracle")}
    out["seeds"], out["loss"] = seeds, " ".join(sorted(losses))
    frozen_label = next(label for label in learners if label.startswith("frozen"))
    headroom = float(np.mean(np.array(out["oracle"]) - np.array(out["frozen"])))
    paired = gains(learners, frozen_label, seeds)
    out["learners"] = {}
    for label, runs in learners.items():
        row = out["learners"][label] = {"recovery": [run[0]["recovery"] for run in runs if run[0]["seed"] in seeds]}
        if label in paired:
            pairing, decision = paired[label]
            row.update(gain=pairing.differences.tolist(), share=decision.mean / headroom, decision=decision.as_dict(),
                       left_out=pairing.note())
    return out


def markdown(summaries: dict) -> str:
    """The headroom table (one row per loss) and the learners' table (one column pair per loss)."""
    n = len(next(iter(summaries.values()))["seeds"])
    lines = [f"Over the recovery window after the switch; levels {interval_label(n)} seeds, unpaired; − frozen: "
             f"{DIFFERENCE_LABEL} by run key, δ = {DELTA:g}, Holm over the learners of each loss.", "",
             "| loss | frozen Θ | oracle | headroom | loss oracle | loss oracle − frozen |", "|" + "---|" * 6]
    for loss, s in summaries.items():
        frozen, oracle, local = (np.array(s[k]) for k in ("frozen", "oracle", "loss_oracle"))
        lines.append(f"| {loss} | {format_interval(frozen)} | {format_interval(oracle)} | "
                     f"{format_interval(oracle - frozen, signed=True)} | {format_interval(local)} | "
                     f"{format_interval(local - frozen, signed=True)} |")
    names = {label.split(" ")[0]: None for s in summaries.values() for label in s["learners"]}
    lines += ["", "| learner | " + " | ".join(f"recovery ({loss}) | − frozen ({loss}) | share ({loss})"
                                               for loss in summaries) + " |", "|" + "---|" * (1 + 3 * len(summaries))]
    for name in names:
        cells = []
        for s in summaries.values():
            label = next((label for label in s["learners"] if label.split(" ")[0] == name), None)
            row = s["learners"].get(label)
            cells += ["—"] * 3 if row is None else [format_interval(row["recovery"]), *_gain_cells(row)]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines += ["", "Decided against the frozen Θ: " + "; ".join(
        f"{loss} {decided_count(r['decision']['verdict'] for r in s['learners'].values() if 'decision' in r)}"
        for loss, s in summaries.items()) + "."]
    return "\n".join(lines)


def _gain_cells(row: dict) -> list:
    """A learner's paired gain over the frozen Θ with its verdict and its share of the headroom ('baseline' for
    the frozen Θ itself)."""
    if "decision" not in row:
        return ["baseline", "—"]
    decision = row["decision"]
    return [difference_cell(Decision(**decision)), f"{100 * row['share']:.0f} %"]
