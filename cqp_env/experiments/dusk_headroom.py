"""Headroom at dusk, the ladder's severity 1.0 (scenarios/dusk_ladder_100.yaml), on the calibrated world beside the
world before its calibration (docs/domain_shift.md, "The dusk ladder"): the headroom study of
`cqp_env.experiments.headroom` on the dusk segment's evaluation worlds, accuracies only."""
from __future__ import annotations

import json
from pathlib import Path

from cqp_env.core.metrics import format_interval, interval_label
from cqp_env.experiments.headroom import METHODS, cut, method_scores, scenario_worlds
from cqp_env.experiments.study import RESULTS

SUMMARY = "headroom on the dusk segment of dusk_ladder_100 (severity 1.0), calibrated world against world version 1"
PAGE = "docs/domain_shift.md"
SEGMENT = "dusk"
PARAMETERS = {
    "full": {"scenario": "dusk_ladder_100", "worlds": "evaluation", "seeds": [0, 1, 2], "frames": 12,
             "oracle_steps": 120, "oracle_restarts": 1},
    "quick": {"scenario": "dusk_ladder_100", "worlds": "evaluation", "seeds": [0], "frames": 2, "oracle_steps": 5,
              "oracle_restarts": 0},
}
# the same study on world version 1, run with that world's code on the same worlds: a record, not rerun
BEFORE_CALIBRATION = RESULTS / "2026-12-24-headroom" / "headroom_dusk100_world1.json"


def run(parameters: dict, workdir: Path) -> dict:
    """{"parameters", "worlds": per world (`headroom.scenario_worlds`), "before_calibration": the record's}."""
    p, workdir = parameters, Path(workdir)
    return {"parameters": parameters, "worlds": scenario_worlds(cut(p["scenario"], p["frames"], workdir), p, workdir),
            "before_calibration": json.loads(BEFORE_CALIBRATION.read_text())["per_world"]}


def blocks(data: dict) -> dict:
    """One row per world version: the methods' and the oracle's accuracy at dusk and the headroom."""
    n = len(data["worlds"])
    lines = [f"The dusk segment, {interval_label(n)} worlds (unpaired levels; the headroom paired by world).", "",
             "| world | pLDA accuracy | fused unary accuracy | CQP accuracy (Θ = 1) | oracle accuracy | headroom |",
             "|---|---|---|---|---|---|"]
    for label, worlds in (("before calibration (version 1)", data["before_calibration"]),
                          ("calibrated (version 2)", data["worlds"])):
        scores = method_scores(worlds, SEGMENT)
        cells = [format_interval(scores[m][:, 1]) for m in (*METHODS, "oracle")]
        cells.append(format_interval(scores["oracle"][:, 1] - scores["cqp"][:, 1], signed=True))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return {"severity-1": "\n".join(lines)}
