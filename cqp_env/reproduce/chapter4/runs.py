"""Chapter 4's runs: the shipped scenarios cut to a configuration's length on evaluation worlds, the runs of a
learner under a loss (and env options) as runner tasks, the hindsight oracle beside them, and both read back.

Every run and oracle file lies under DIR/chapter4/.runs/ in the runner's layout, keyed by the runner, so an
interrupted `reproduce` redoes only what is missing or stale.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

import yaml

from cqp_env.runs.oracle_fits import OracleFile, fit_oracle_files
from cqp_env.runs.runner import RunTask, frames_cache, read_csv
from cqp_env.scenarios import Scenario, cut_mapping, load_scenario
from cqp_env.core.storage import write_text_atomic

WORLDS = "evaluation"


def cut_scenario(path, folder, frames=None, recovery_frames=None) -> Scenario:
    """`path` on evaluation worlds, each segment cut to `frames` (None: its own), a gradual join to at most half
    of it, recovery over at most `recovery_frames`. The scenario is read once and the cut one travels to the runs
    (its loss, profiles and learners resolved with the file); `folder`/<name>.yaml is written as its record,
    which nothing reads back."""
    scenario = load_scenario(path)
    mapping = cut_mapping(scenario, frames, recovery_frames, worlds=WORLDS)
    segments = []
    for segment, raw in zip(scenario.segments, mapping["segments"]):
        join = raw.get("join")
        segments.append(replace(segment, stop=segment.start + int(raw["frames"]),
                                blend=int(join["gradual"]) if segment.blend else 0))
    record = write_text_atomic(Path(folder) / f"{mapping['name']}.yaml", yaml.safe_dump(mapping, sort_keys=False))
    return replace(scenario, segments=tuple(segments), recovery_frames=mapping["recovery_frames"], worlds=WORLDS,
                   document=mapping, path=Path(record))


@dataclass(frozen=True)
class Runs:
    """One learner under one loss (and env options) on one cut scenario, one run per run seed."""

    scenario: Scenario     # the cut scenario
    learner: str
    options: tuple         # (key, value) env overrides, the loss among them
    seeds: tuple

    def tasks(self, out) -> list:
        """The runner tasks (the env gives run seed k its evaluation worlds, the scenario says `worlds:`)."""
        return [RunTask(self.scenario, self.learner, int(s), str(out), self.options, self.scenario.name)
                for s in self.seeds]


def env_options(loss: str, **extra) -> tuple:
    """The env overrides of a run under `loss` (plus e.g. B), as a RunTask holds them."""
    return tuple(sorted({"loss": loss, **extra}.items()))


def read_runs(runs: Runs, out) -> list:
    """[(summary, per-frame columns)] of every run seed, in seed order; a missing run is a FileNotFoundError."""
    result = []
    for task in runs.tasks(out):
        if not task.summary_path.exists():
            raise FileNotFoundError(f"{task.summary_path}: run not finished")
        result.append((json.loads(task.summary_path.read_text()), read_csv(task.frames_path)))
    return result


def oracle_file(out, scenario: Scenario, seed: int) -> Path:
    """Where the oracle of a cut scenario and run seed lies: beside its runs, named as `cqp-env oracle` names it
    (OUT/<scenario>/oracle__<options>__seed<k>.json, a run's name with `oracle` for the learner)."""
    return RunTask(scenario, "oracle", int(seed), str(out), (("loss", ORACLE_LOSS),)).summary_path


ORACLE_LOSS = "thesis"  # the oracle is fitted from ground truth: its Θ and accuracy do not depend on the loss


def fit_oracles(scenarios, seeds, out, budget, backend: str = "local", workers: int = 2, address: str | None = None,
                progress: bool = True):
    """The oracle of every cut scenario and run seed that has none yet, on the backend (cqp_env.runs.oracle_fits)."""
    oracles = [OracleFile(oracle_file(out, s, k), s, int(k), frames_cache(out), budget, {"loss": ORACLE_LOSS})
               for s in scenarios for k in seeds]
    fit_oracle_files([o for o in oracles if not o.current()], backend, workers, address, progress)


def read_oracles(scenario: Scenario, seeds, out) -> list:
    """The oracle files of a cut scenario, one per run seed, in seed order."""
    return [json.loads(oracle_file(out, scenario, s).read_text()) for s in seeds]
