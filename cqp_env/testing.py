"""Assertions for a learner author's own test suite: does my learner beat a baseline on a drift scenario?

Runs learners through `SegmentationStream` on a scenario (problem-level scenarios run in seconds), seeded,
in memory, and compares their post-switch recovery: the mean accuracy over the first ``within`` frames
after each switch (prequential, Figure 4.9). Levels are printed over seeds (unpaired); differences to a
baseline are paired by seed and judged by `decide` (docs/design.md "Fair comparisons").

>>> from cqp_env.testing import assert_recovers, compare_learners
>>> table = compare_learners(["frozen", "adagrad"], "problems_switch_small", seeds=range(5))  # doctest: +SKIP
>>> print(table)                                                                              # doctest: +SKIP
>>> assert_recovers("adagrad-reset", baseline="frozen", scenario="problems_switch_small",
...                 seeds=range(10), delta=0.01)                                               # doctest: +SKIP
"""
from __future__ import annotations

import copy
import warnings
from dataclasses import dataclass, field

import numpy as np

import learners
from cqp_env.online.env import SegmentationStream
from cqp_env.core.metrics import format_interval, interval_label
from cqp_env.core.paired import DIFFERENCE_LABEL, decide, decide_family, difference_cell, pair_runs
from cqp_env.runs.runner import run_episode, summarise
from cqp_env.scenarios import load_scenario

METRICS = ("recovery", "accuracy", "macro_f1", "loss")
DELTA = 0.01  # one point of recovery: the difference a verdict calls equivalent within (decide's δ)
__all__ = ["Comparison", "assert_recovers", "compare_learners", "decide"]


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
    """Results of `compare_learners`: one summary per (learner, seed) in ``runs``; printable as a table of levels
    over seeds (unpaired) and of each learner's recovery against ``baseline`` (paired by seed, with its verdict;
    default baseline: the first learner)."""

    scenario: str
    within: int
    switch_frames: list
    runs: list = field(default_factory=list)  # dicts: learner, seed, recovery, accuracy, macro_f1, loss, resets
    baseline: str | None = None
    delta: float = DELTA

    def values(self, learner: str, metric: str = "recovery") -> np.ndarray:
        """Per-seed values of a metric for one learner (in seed order)."""
        found = [run[metric] for run in self.runs if run["learner"] == learner]
        if not found:
            raise KeyError(f"no runs of learner {learner!r}; compared: {', '.join(self.learners)}")
        return np.array(found, dtype=np.float64)

    @property
    def learners(self) -> list:
        return list(dict.fromkeys(run["learner"] for run in self.runs))

    @property
    def baseline_name(self) -> str:
        """The learner the others are paired against: ``baseline``, else the first learner."""
        return self.baseline or self.learners[0]

    def mean(self, metric: str = "recovery") -> dict:
        """Learner -> mean of a metric over seeds."""
        return {name: float(np.nanmean(self.values(name, metric))) for name in self.learners}

    def differences(self, learner: str, metric: str = "recovery") -> np.ndarray:
        """learner − baseline of a metric, paired by seed (seeds that ran for one of them only left out)."""
        def records(name):
            return [{"seed": run["seed"], "value": run[metric]} for run in self.runs if run["learner"] == name]

        self.values(learner, metric)  # a KeyError naming the learners for a mistyped one
        return pair_runs(records(learner), records(self.baseline_name), lambda r: r["value"]).differences

    def decisions(self, metric: str = "recovery") -> dict:
        """{learner: Decision} of every learner but the baseline against it, paired by seed, δ = ``delta``; a
        family under Holm when there are several."""
        others = [name for name in self.learners if name != self.baseline_name]
        return decide_family({name: self.differences(name, metric) for name in others}, delta=self.delta)

    def _cells(self, name: str, decisions: dict) -> list:
        """A row's levels over seeds and its paired recovery difference (or 'baseline')."""
        cells = [format_interval(self.values(name, m), digits=1 if m == "loss" else 3) for m in METRICS]
        cells.append(f"{np.mean(self.values(name, 'resets')):.1f}")
        return cells + [difference_cell(decisions[name]) if name in decisions else "baseline"]

    def __str__(self) -> str:
        width = max([len("learner")] + [len(name) for name in self.learners]) + 2
        head = f"{'learner':<{width}}" + "".join(f"{m:>22}" for m in METRICS) + f"{'resets':>8}  Δ recovery"
        decisions = self.decisions()
        lines = [f"scenario {self.scenario}: switches at frames {self.switch_frames}, recovery over "
                 f"{self.within} frames; {self.label()}", self.difference_label(), head]
        for name in self.learners:
            *levels, resets, difference = self._cells(name, decisions)
            lines.append(f"{name:<{width}}" + "".join(f"{c:>22}" for c in levels) + f"{resets:>8}  {difference}")
        return "\n".join(lines)

    def label(self) -> str:
        """What the level cells hold: 'mean ± 95 % CI (t), n = 5 seeds, unpaired' (the values below three seeds)."""
        counts = sorted({len(self.values(name, "recovery")) for name in self.learners})
        return (interval_label(counts[0]) + " seeds" if len(counts) == 1 else
                f"mean ± 95 % CI (t) over n = {'/'.join(map(str, counts))} seeds") + ", unpaired"

    def difference_label(self) -> str:
        """What the Δ cells hold: recovery − the baseline's, paired by seed, the verdict at δ, Holm's family."""
        others = len(self.learners) - 1
        return (f"Δ recovery vs {self.baseline_name}: {DIFFERENCE_LABEL} by seed, δ = {self.delta:g}"
                + (f", Holm over {others} learners" if others > 1 else ""))

    def markdown(self) -> str:
        """The table in Markdown under two lines saying what its cells hold: mean ± 95 % CI (t) over seeds of
        recovery, accuracy, macro F1 and the loss (the values themselves below three seeds), mean resets, and
        recovery − the baseline's paired by seed with its verdict."""
        decisions = self.decisions()
        lines = [f"{self.scenario}: {self.label()}", self.difference_label(), "",
                 f"| learner | recovery | accuracy | macro F1 | mean loss | resets | Δ recovery vs {self.baseline_name} "
                 "(paired) |", "|---|---|---|---|---|---|---|"]
        lines += [f"| {name} | " + " | ".join(self._cells(name, decisions)) + " |" for name in self.learners]
        return "\n".join(lines)


def compare_learners(learners, scenario, seeds=(0, 1, 2), within=None, env_options=None, baseline=None,
                     delta=DELTA) -> Comparison:
    """Run every learner on the scenario once per seed (same env seed for all learners) and collect
    recovery (mean accuracy over the first ``within`` frames after each switch; default: the scenario's
    ``recovery_frames``), mean accuracy and macro F1 over the stream, the mean self-supervised loss of the
    update steps (a learner can lower it and still lose accuracy: it is not the accuracy), and the
    learner's reset count.

    ``learners``: spec strings (``"adagrad:lr=0.05"``), `learners.Learner` instances (copied per run) or
    factories, as a list or a mapping label -> learner. ``env_options`` override the scenario's ``env``.
    The table pairs every learner's recovery with ``baseline``'s (a label among them; default the first) by
    seed and gives `decide`'s verdict at ``delta``.
    """
    spec = load_scenario(scenario)
    if not spec.switch_frames():
        raise ValueError(f"scenario {spec.name!r} has no switch to recover from")
    within = spec.recovery_frames if within is None else int(within)
    if within < 1:
        raise ValueError(f"within must be a positive number of frames, got {within!r}")
    named = learners.items() if isinstance(learners, dict) else [(_label(s), s) for s in learners]
    labels = [label for label, _ in named]
    if baseline is not None and baseline not in labels:
        raise ValueError(f"baseline {baseline!r} is not among the compared learners {labels}")
    result = Comparison(scenario=spec.name, within=within, switch_frames=list(spec.switch_frames()),
                        baseline=baseline, delta=delta)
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


def _delta_from_margin(delta, margin):
    """`assert_recovers`'s δ when the deprecated ``margin`` is given: a positive margin becomes δ, else δ stays."""
    warnings.warn("assert_recovers(margin=…) is deprecated and will be removed in the next release: the assertion "
                  "now asks for the verdict 'better' (the paired 95 % t interval of the gain above 0); pass "
                  "delta=… (the difference called equivalent) instead", DeprecationWarning, stacklevel=3)
    return float(margin) if margin > 0 else delta


def assert_recovers(learner, baseline="frozen", scenario="problems_switch_small", within=None, seeds=(0, 1, 2),
                    delta=DELTA, env_options=None, *, margin=None) -> Comparison:
    """Assert that ``learner``'s recovery after the scenario's switches is better than ``baseline``'s: `decide`'s
    verdict "better" on the per-seed differences (paired by seed, the env seeded alike for both: the 95 % t
    interval of the mean gain lies above 0); ``delta`` (recovery units, 0.01 = one point) tells an equivalent
    result from an undecided one in the message. Returns the comparison.

    ``margin`` (deprecated, one release): a positive margin is taken as ``delta``, with a DeprecationWarning.
    The AssertionError message holds the verdict, how many seeds would resolve δ and the whole table, so a
    failing test says by how much it failed.
    """
    if margin is not None:
        delta = _delta_from_margin(delta, margin)
    table = compare_learners({"learner": learner, "baseline": baseline}, scenario, seeds=seeds, within=within,
                             env_options=env_options, baseline="baseline", delta=delta)
    decision = table.decisions()["learner"]
    if decision.verdict != "better":
        raise AssertionError(
            f"{_label(learner)} does not recover better than {_label(baseline)}: {decision.verdict}, mean gain "
            f"{difference_cell(decision)} over {decision.n} seeds (per seed "
            f"{np.round(table.differences('learner'), 3).tolist()}); about {decision.worlds_needed} seeds would "
            f"resolve δ = {delta:g} at this spread\n{table}")
    return table
