"""Headroom and lift per test drive on evaluation worlds: what the CRF adds to its unaries at Θ = 1, and what a
fixed Θ fitted on the ground truth (the hindsight oracle, cqp_env.oracle) could add (docs/domain_shift.md,
"Evaluation"). Per drive and world: macro F1 and accuracy of the pLDA argmax, of the fused unary of Eq. 4.1, of
the CQP at Θ = 1 and of the oracle; the table's means ± 95 % CI (t) over worlds."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from cqp_env.commands import scenario_for_run
from cqp_env.core.metrics import format_interval, frame_metrics, interval_label
from cqp_env.core.storage import write_text_atomic
from cqp_env.crf import solve_relaxed
from cqp_env.online.env import SegmentationStream
from cqp_env.oracle import OracleBudget, scenario_oracles
from cqp_env.reproduce.chapter4.thesis import TABLE_4_2
from cqp_env.scenarios import derived_mapping, scenario_path

SUMMARY = "per test drive on evaluation worlds: pLDA, fused unary and CQP at Θ = 1 against the hindsight oracle"
PAGE = "docs/domain_shift.md"
METHODS = ("plda", "unary", "cqp")
# the oracle's budget is reduced (its headroom a lower bound); worlds from scenarios.WORLD_RANGES["evaluation"]
PARAMETERS = {
    "full": {"drives": ["0071", "0095", "0038", "0093", "0021", "0043", "0059"], "worlds": "evaluation",
             "seeds": [0, 1, 2], "frames": 12, "oracle_steps": 120, "oracle_restarts": 1},
    "quick": {"drives": ["0093"], "worlds": "evaluation", "seeds": [0], "frames": 2, "oracle_steps": 5,
              "oracle_restarts": 0},
}
# CQP accuracy → oracle accuracy (headroom) per drive from the same study on the world before its calibration
# (2026-12-15, world version 1): a record, kept beside the figures of the current world
BEFORE_CALIBRATION = {"0071": "0.792 → 0.910 (+0.118)", "0095": "0.896 → 0.930 (+0.035)",
                      "0038": "0.905 → 0.936 (+0.030)", "0093": "0.898 → 0.935 (+0.036)",
                      "0021": "0.908 → 0.944 (+0.036)", "0043": "0.736 → 0.885 (+0.149)",
                      "0059": "0.902 → 0.913 (+0.011)"}


def run(parameters: dict, workdir: Path) -> dict:
    """{"parameters", "drives": {drive: per world (`scenario_worlds`)}, "before_calibration"} of every drive's
    scenario cut to `frames`, frames prepared through workdir/.cache."""
    p, workdir = parameters, Path(workdir)
    drives = {drive: scenario_worlds(cut(f"drive_{drive}", p["frames"], workdir), p, workdir) for drive in p["drives"]}
    return {"parameters": parameters, "drives": drives,
            "before_calibration": {drive: BEFORE_CALIBRATION[drive] for drive in p["drives"]}}


def cut(name: str, frames: int, workdir: Path) -> Path:
    """The shipped scenario `name` with every segment cut to `frames`, written into `workdir`."""
    mapping = derived_mapping(scenario_path(name), name=f"{name}_{frames}f")
    for segment in mapping["segments"]:
        segment["frames"] = frames
    return write_text_atomic(workdir / f"{mapping['name']}.yaml", yaml.safe_dump(mapping, sort_keys=False))


def scenario_worlds(source: Path, p: dict, workdir: Path) -> list:
    """One entry per run seed (one world per segment): {"seed", "world_seeds", "segments": {segment: {method:
    [macro F1, accuracy]}}}, the oracle's among the methods."""
    budget = OracleBudget(steps=p["oracle_steps"], restarts=p["oracle_restarts"])
    worlds = []
    for seed in p["seeds"]:
        scenario = scenario_for_run(source, seed, p["worlds"], workdir)
        env = SegmentationStream(scenario, cache_dir=workdir / ".cache")
        env.reset(seed=seed)
        segments = segment_scores(env)
        oracles = scenario_oracles(scenario, seed=seed, cache_dir=workdir / ".cache", budget=budget, progress=False)
        for segment in oracles["segments"]:
            segments[segment["name"]]["oracle"] = [segment["oracle"]["macro_f1"], segment["oracle"]["accuracy"]]
        worlds.append({"seed": seed, "world_seeds": [int(s) for s in env.scenario_frames.world_seeds],
                       "segments": segments})
    return worlds


def segment_scores(env) -> dict:
    """{segment: {method: [mean macro F1, mean accuracy] over its frames}} for the env's stream at Θ = 1."""
    stream, options = env.scenario_frames, env.options
    out, first = {}, 0
    for segment in env.scenario.segments:
        per_frame = {method: [] for method in METHODS}
        for index in range(first, first + segment.frames):
            frame = stream.frame(index)
            problem = frame.problem
            labels = {"plda": problem.plda.argmax(1), "unary": problem.unary.argmax(1),
                      "cqp": solve_relaxed(problem, np.ones(21), pairwise=options.pairwise,
                                           max_iter=options.iterations).labels}
            for method, predicted in labels.items():
                metrics = frame_metrics(problem, predicted, frame.pixel_labels)
                per_frame[method].append((metrics["macro_f1"], metrics["accuracy"]))
        first += segment.frames
        out[segment.name] = {method: np.nanmean(np.array(values), axis=0).tolist()
                             for method, values in per_frame.items()}
    return out


def blocks(data: dict) -> dict:
    """The table of every drive: F1 and accuracy per method over worlds, the thesis's fixed-Θ CQP F1, the headroom
    oracle − CQP accuracy, and the world before its calibration."""
    n = len(data["parameters"]["seeds"])
    lines = [f"Per drive, {interval_label(n)} worlds (unpaired levels; the headroom paired by world).", "",
             "| drive | pLDA F1 | fused unary F1 | CQP F1 (Θ = 1) | thesis CQP F1 (Table 4.2) | pLDA accuracy | "
             "fused unary accuracy | CQP accuracy | oracle accuracy | headroom | old world: CQP accuracy → oracle "
             "(headroom) |", "|" + "---|" * 11]
    for drive, worlds in data["drives"].items():
        scores = method_scores(worlds)
        thesis = TABLE_4_2.get(drive)
        cells = [format_interval(scores[m][:, 0]) for m in METHODS]
        cells.append(f"{thesis['f1'][0]:.3f}" if thesis else "—")
        cells += [format_interval(scores[m][:, 1]) for m in (*METHODS, "oracle")]
        cells.append(format_interval(scores["oracle"][:, 1] - scores["cqp"][:, 1], signed=True))
        lines.append(f"| {drive} | " + " | ".join(cells) + f" | {data['before_calibration'][drive]} |")
    return {"evaluation": "\n".join(lines)}


def method_scores(worlds: list, segment: str | None = None) -> dict:
    """{method: array (worlds × [macro F1, accuracy])} of one segment (the only one when not named)."""
    def scores(world):
        return world["segments"][segment] if segment else next(iter(world["segments"].values()))

    return {m: np.array([scores(w)[m] for w in worlds]) for m in (*METHODS, "oracle")}
