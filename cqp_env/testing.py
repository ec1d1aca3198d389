"""Assertions for a learner author's own test suite: does my learner beat a baseline on a drift scenario?

Runs learners through `SegmentationStream` on a scenario (problem-level scenarios run in seconds), seeded,
in memory, and compares their post-switch recovery: the mean accuracy over the first ``within`` frames
after each switch (prequential, Figure 4.9).

>>> from cqp_env.testing import assert_recovers, compare_learners
>>> table = compare_learners(["frozen", "adagrad"], "problems_switch_small", seeds=(0,))  # doctest: +SKIP
>>> print(table)                                                                           # doctest: +SKIP
>>> assert_recovers("adagrad-reset", baseline="frozen", scenario="problems_switch_small",
...                 within=20, seeds=(0, 1), margin=0.05)                                   # doctest: +SKIP
"""
from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np

import learners
from cqp_env.online.env import SegmentationStream
from cqp_env.core.metrics import format_interval, interval_label
from cqp_env.core.paired import decide  # noqa: F401  (public: a verdict for users' own test suites)
from cqp_env.runs.runner import run_episode, summarise
from cqp_env.scenarios import load_scenario

METRICS = ("recovery", "accuracy", "macro_f1", "loss")


def _learner(spec):
    """A fresh learner from a spec string, a `learners.Learner` (copied) or a zero-argument factory."""
    if isinstance(spec, str):
        return learners.make_from_spec(spec)
    if isinstance(spec, learners.Learner):
        return copy.deepcopy(spec)
    if callable(spec):
        made = spec()
        if not isinstance(made, learners.Learner):
            raise TypeError(f"learner factory {spec!r} returned {made!r}, not a learners.Learner")
        return made
    raise TypeError(f"a learner must be a spec string, a learners.Learner or a factory, got {spec!r}")


def _label(spec) -> str:
    return spec if isinstance(spec, str) else getattr(spec, "name", None) or getattr(spec, "__name__", repr(spec))


@dataclass
class Comparison:
    """Results of `compare_learners`: one summary per (learner, seed) in ``runs``; printable as a table."""

    scenario: str
    within: int
    switch_frames: list
    runs: list = field(default_factory=list)  # dicts: learner, seed, recovery, accuracy, macro_f1, loss, resets

    def values(self, learner: str, metric: str = "recovery") -> np.ndarray:
        """Per-seed values of a metric for one learner (in seed order)."""
        found = [run[metric] for run in self.runs if run["learner"] == learner]
        if not found:
            raise KeyError(f"no runs of learner {learner!r}; compared: {', '.join(self.learners)}")
        return np.array(found, dtype=np.float64)

    @property
    def learners(self) -> list:
        return list(dict.fromkeys(run["learner"] for run in self.runs))

    def mean(self, metric: str = "recovery") -> dict:
        """Learner -> mean of a metric over seeds."""
        return {name: float(np.nanmean(self.values(name, metric))) for name in self.learners}

    def __str__(self) -> str:
        width = max([len("learner")] + [len(name) for name in self.learners]) + 2
        head = f"{'learner':<{width}}" + "".join(f"{m:>22}" for m in METRICS) + f"{'resets':>8}"
        lines = [f"scenario {self.scenario}: switches at frames {self.switch_frames}, recovery over "
                 f"{self.within} frames; {self.label()}", head]
        for name in self.learners:
            cells = [format_interval(self.values(name, m), digits=1 if m == "loss" else 3) for m in METRICS]
            lines.append(f"{name:<{width}}" + "".join(f"{c:>22}" for c in cells)
                         + f"{np.mean(self.values(name, 'resets')):>8.1f}")
        return "\n".join(lines)

    def label(self) -> str:
        """What the cells hold: 'mean ± 95 % CI (t), n = 5 seeds' (or the values, below three seeds)."""
        counts = sorted({len(self.values(name, "recovery")) for name in self.learners})
        return interval_label(counts[0]) + " seeds" if len(counts) == 1 else \
            f"mean ± 95 % CI (t) over n = {'/'.join(map(str, counts))} seeds"

    def markdown(self) -> str:
        """The table in Markdown under a line saying what its cells hold: mean ± 95 % CI (t) over seeds of
        recovery, accuracy, macro F1 and the loss (the values themselves below three seeds), mean resets."""
        lines = [f"{self.scenario}: {self.label()}", "",
                 "| learner | recovery | accuracy | macro F1 | mean loss | resets |", "|---|---|---|---|---|---|"]
        for name in self.learners:
            cells = [format_interval(self.values(name, metric)) for metric in ("recovery", "accuracy", "macro_f1")]
            cells += [format_interval(self.values(name, "loss"), digits=1),
                      f"{np.mean(self.values(name, 'resets')):.1f}"]
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
        return "\n".join(lines)


def compare_learners(learners, scenario, seeds=(0, 1, 2), within=None, env_options=None) -> Comparison:
    """Run every learner on the scenario once per seed (same env seed for all learners) and collect
    recovery (mean accuracy over the first ``within`` frames after each switch; default: the scenario's
    ``recovery_frames``), mean accuracy and macro F1 over the stream, the mean self-supervised loss of the
    update steps (a learner can lower it and still lose accuracy: it is not the accuracy), and the
    learner's reset count.

    ``learners``: spec strings (``"adagrad:lr=0.05"``), `learners.Learner` instances (copied per run) or
    factories, as a list or a mapping label -> learner. ``env_options`` override the scenario's ``env``.
    """
    spec = load_scenario(scenario)
    if not spec.switch_frames():
        raise ValueError(f"scenario {spec.name!r} has no switch to recover from")
    within = spec.recovery_frames if within is None else int(within)
    if within < 1:
        raise ValueError(f"within must be a positive number of frames, got {within!r}")
    named = learners.items() if isinstance(learners, dict) else [(_label(s), s) for s in learners]
    result = Comparison(scenario=spec.name, within=within, switch_frames=list(spec.switch_frames()))
    for label, learner_spec in named:
        for seed in seeds:
            env = SegmentationStream(spec, **(env_options or {}))
            agent = _learner(learner_spec)
            rows, _ = run_episode(env, agent, int(seed), label=label)
            summary = summarise(rows, spec.switch_frames(), within)
            result.runs.append({"learner": label, "seed": int(seed), "recovery": summary["recovery"],
                                "accuracy": summary.get("accuracy", float("nan")),
                                "macro_f1": summary.get("macro_f1", float("nan")),
                                "loss": float(np.nanmean([row["loss"] for row in rows])),
                                "resets": summary["learner_resets"]})
            env.close()
    return result


def assert_recovers(learner, baseline="frozen", scenario="problems_switch_small", within=None, seeds=(0, 1, 2),
                    margin=0.0, env_options=None) -> Comparison:
    """Assert that ``learner``'s recovery after the scenario's switches beats ``baseline``'s by more than
    ``margin`` (accuracy points, mean over ``seeds``, the env seeded alike for both); returns the comparison.

    The AssertionError message holds the whole table, so a failing test says by how much it failed.
    """
    table = compare_learners({"learner": learner, "baseline": baseline}, scenario, seeds=seeds, within=within,
                             env_options=env_options)
    ours, theirs = table.values("learner"), table.values("baseline")
    gain = float(np.nanmean(ours - theirs))
    if not gain > margin:
        raise AssertionError(
            f"{_label(learner)} does not recover better than {_label(baseline)} by > {margin}: mean gain "
            f"{gain:+.3f} (per seed {np.round(ours - theirs, 3).tolist()})\n{table}")
    return table
