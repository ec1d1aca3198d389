"""Every shipped learner on the problem-level abrupt switch under each named loss: recovery, accuracy, macro F1,
mean loss and resets over run seeds, each learner's recovery paired against the frozen Θ (docs/learners.md,
"Measured"). The runs are `cqp_env.testing.compare_learners`'; the table is its Comparison's."""
from __future__ import annotations

from cqp_env.testing import Comparison, compare_learners

SUMMARY = "learners on problems_switch_small under each loss: levels over run seeds, recovery vs frozen (paired)"
PAGE = "docs/learners.md"
LEARNERS = ["frozen", "sgd:lr=0.001", "adagrad", "adagrad-reset", "drift-reset",
            "drift-reset:signal=unary_confidence,detector='page-hinkley:threshold=1,delta=0.02,min_instances=20'",
            "adadelta", "rmsprop", "adam:lr=0.01", "vsgd", "cocob"]
# illustrative run seeds of a fixed-world problem scenario (docs/design.md "World seeds": below 1000)
PARAMETERS = {
    "full": {"scenario": "problems_switch_small", "losses": ["thesis-per-step", "thesis"], "seeds": [0, 1, 2, 3, 4],
             "within": 20, "learners": LEARNERS},
    "quick": {"scenario": "problems_switch_small", "losses": ["thesis"], "seeds": [0], "within": 20,
              "learners": ["frozen", "adagrad"]},
}


def run(parameters: dict, workdir=None) -> dict:
    """{"parameters", "losses": {loss: {"scenario", "within", "switch_frames", "runs"}}}: one summary per learner
    and run seed under each loss (in memory: nothing goes to `workdir`)."""
    losses = {}
    for loss in parameters["losses"]:
        table = compare_learners(parameters["learners"], parameters["scenario"], seeds=tuple(parameters["seeds"]),
                                 within=parameters["within"], env_options={"loss": loss})
        losses[loss] = {"scenario": table.scenario, "within": table.within,
                        "switch_frames": list(table.switch_frames), "runs": table.runs}
    return {"parameters": parameters, "losses": losses}


def blocks(data: dict) -> dict:
    """One block per loss: what ran, then the Comparison's table."""
    out = {}
    for loss, entry in data["losses"].items():
        table = Comparison(entry["scenario"], entry["within"], entry["switch_frames"], entry["runs"])
        out[loss] = (f"Loss `{loss}`, scenario `{table.scenario}` ({len(table.runs)} runs), switches at frames "
                     f"{table.switch_frames}, recovery over the {table.within} frames after the switch.\n\n"
                     f"{table.markdown()}")
    return out
