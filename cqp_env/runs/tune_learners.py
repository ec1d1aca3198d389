"""Every learner's own rate tuned with one budget under each loss (docs/design.md "Fair comparisons"): one
LearnerSearch (cqp_env.runs.tune_loss) per (loss, learner) in OUT/<loss>/<learner>.yaml with its resumable journal,
then their chosen specs gathered in OUT/learners.yaml, the file cqp_env.runs.learner_specs reads (shipped as
cqp_env/runs/learners.yaml). A finished search with the same budget and seeds is read back, not rerun. On Ray, every
search's trials run as Ray jobs (cqp_env.runs.tune_loss) on one connection, started once for all of them."""
from __future__ import annotations

import contextlib
import datetime
from pathlib import Path

import yaml

from cqp_env.runs.learner_specs import read_learner_specs
from cqp_env.crf.loss_file import resolve_loss
from cqp_env.core.storage import write_text_atomic
from cqp_env.runs.ray_backend import connected
from cqp_env.runs.tune_loss import RATE_KEYS, LearnerSearch, training_scenarios, tune
import learners


def tunable() -> tuple:
    """Every learner with a rate to tune (all but `frozen`, which has no hyperparameter)."""
    return tuple(n for n in learners.available() if RATE_KEYS.get(n, "lr") in learners.make(n).hyper)


def finished(out: Path, trials: int, choose, held_out) -> dict | None:
    """The record of a finished search in `out` with at least `trials` trials on the same seeds, else None."""
    if not out.exists():
        return None
    record = yaml.safe_load(out.read_text()).get("provenance", {})
    same = (record.get("choose", {}).get("run_seeds") == list(choose)
            and record.get("held_out", {}).get("run_seeds") == list(held_out))
    return record if same and record.get("trials", {}).get("complete", 0) >= trials else None


def tune_learners(paths, out_dir, losses, names=None, trials: int = 12, workers: int = 2, choose=(10, 11, 12, 13),
                  held_out=(20, 21, 22, 23), cache_dir=None, command: str = "", progress: bool = True,
                  backend: str = "local", address: str | None = None, imports=()) -> dict:
    """Run (or read back) every (loss, learner) search, `workers` trials at once on a local pool or on Ray (the
    cluster at `address`, else a local Ray of `workers` CPUs, its workers importing `imports`), and write
    OUT/learners.yaml; returns its mapping."""
    out_dir = Path(out_dir)
    names = tuple(names or tunable())
    choose, held_out = [int(s) for s in choose], [int(s) for s in held_out]
    training_scenarios(paths)  # a bad scenario, learner or loss is an error before any search starts
    for name in names:
        for loss in losses:
            LearnerSearch(name, loss)
    target = out_dir / "learners.yaml"
    data = read_learner_specs(target) or {"losses": {}}
    with connected(address, workers) if backend == "ray" else contextlib.nullcontext():
        for loss in losses:
            choice = resolve_loss(loss)
            entry = data["losses"].get(loss)
            if entry is None or entry["digest"] != choice.digest:
                entry = data["losses"][loss] = {"digest": choice.digest, "learners": {}}
            for name in names:
                out = out_dir / loss / f"{name}.yaml"
                record = finished(out, trials, choose, held_out)
                if record is None:
                    if progress:
                        print(f"tune-learners: {name} under the loss {loss}", flush=True)
                    record = tune(paths, out, trials, workers, choose, held_out, cache_dir=cache_dir, command=command,
                                  progress=progress, search=LearnerSearch(name, loss), backend=backend, address=address,
                                  imports=imports)
                entry["learners"][name] = {"spec": record["learner"], "best_value": record["best_value"],
                                           "defaults_value": record["defaults_value"],
                                           "held_out": record["held_out_score"], "trials": record["trials"]["complete"]}
                data["provenance"] = {
                    "method": "cqp-env tune-learners: one Optuna TPE search per learner and loss over the learner's "
                              "rate (adagrad-reset: lr, delta, v) in [default/30, default·30], log; the same budget "
                              "for all",
                    "command": command, "trials": int(trials), "scenarios": [str(p) for p in paths],
                    "choose": choose, "held_out": held_out,
                    "written": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")}
                write_text_atomic(target, yaml.safe_dump(data, sort_keys=False, allow_unicode=True, width=110))
    return data
