"""A contest: learners against one baseline on a scenario's worlds, paired world by world, with a verdict for each
(better, worse, equivalent within ±δ, undecided), the family-wise error held by Holm and, when worlds are added
until every verdict is decided, a boundary valid under that optional stopping (cqp_env.core.paired).

A world is run seed k's worlds of the chosen range (segment i gets world seed base + 10·k + i); on problem-level
scenarios it is run seed k's problem stream. Runs go through the sweep (resumable: finished runs in OUT are
read back), and the contest writes OUT/contest.json, OUT/contest.md and OUT/contest.png.

>>> from cqp_env.runs.contest import Contest, run_contest
>>> contest = Contest.build("problems_switch_small", ["adagrad-reset"], out="out/contest")  # doctest: +SKIP
>>> print(run_contest(contest, n_worlds=10).table())                                          # doctest: +SKIP
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from tqdm import tqdm

from cqp_env.core.metrics import SUMMARY_METRICS, format_number
from cqp_env.core.paired import ALPHA, MIN_WORLDS, decide_family, pair_runs
from cqp_env.core.storage import atomic_open, write_text_atomic
from cqp_env.runs.learner_specs import tuned_specs
from cqp_env.runs.runner import RunTask, sweep
from cqp_env.scenarios import RANGE_RUN_SEEDS, WORLD_RANGES, cut_mapping, fixed_worlds, load_scenario
# matplotlib is imported inside `plot_contest`: it is slow to load and the table needs none of it

BLOCK = 5  # worlds added at a time by --until-decided


def resolve_specs(names, loss: str) -> dict:
    """{name: (spec, origin)}: a bare learner name runs the spec `cqp-env tune-learners` chose for it under `loss`
    (origin 'tuned under LOSS'), or its defaults where none was chosen; a spec with parameters runs as given."""
    tuned = tuned_specs(loss)
    resolved = {}
    for name in names:
        if ":" in name:
            resolved[name] = (name, "as given")
        elif name in tuned:
            resolved[name] = (tuned[name], f"tuned under {loss}")
        else:
            resolved[name] = (name, "defaults")
    return resolved


@dataclass
class Contest:
    """What is compared, on which worlds, by which metric and δ; `specs` maps each name (baseline first) to
    (spec, origin)."""

    scenario: object             # the Scenario (cut to `frames` when asked)
    baseline: str
    specs: dict
    out: Path
    worlds: str = "evaluation"
    metric: str = "recovery"
    delta: float = 0.01
    alpha: float = ALPHA
    overrides: dict = field(default_factory=dict)
    imports: tuple = ()

    @classmethod
    def build(cls, scenario, learners, out, baseline="frozen", worlds="evaluation", metric=None, delta=0.01,
              alpha=ALPHA, frames=None, overrides=None, imports=()) -> "Contest":
        """A contest from a scenario file or name, learner names or specs, and the options of `cqp-env contest`;
        a bad metric or world range is a ValueError naming it."""
        scenario = load_scenario(scenario)
        out = Path(out)
        if worlds not in WORLD_RANGES:
            raise ValueError(f"--worlds {worlds}: a contest pairs learners on different worlds, so it takes a range "
                             f"({', '.join(WORLD_RANGES)})")
        if frames is not None:
            scenario = _cut(scenario, int(frames), out)
        metric = metric or ("recovery" if scenario.switch_frames() else "accuracy")
        if metric not in SUMMARY_METRICS:
            raise ValueError(f"--metric {metric}: choose from {', '.join(SUMMARY_METRICS)}")
        if metric == "recovery" and not scenario.switch_frames():
            raise ValueError(f"--metric recovery: scenario {scenario.name!r} has no switch to recover from")
        overrides = dict(overrides or {})
        names = list(dict.fromkeys([baseline, *[n for n in learners if n != baseline]]))
        if len(names) < 2:
            raise ValueError("a contest needs at least one learner besides the baseline")
        specs = resolve_specs(names, str(overrides.get("loss", scenario.env.loss)))
        return cls(scenario, baseline, specs, out, worlds, metric, float(delta), float(alpha), overrides,
                   tuple(imports))

    @property
    def learners(self) -> list:
        """The names compared against the baseline."""
        return [name for name in self.specs if name != self.baseline]

    def tasks(self, n_worlds: int) -> dict:
        """{name: [RunTask per run seed 0..n−1]}, the scenario fixed to each run seed's worlds (its record under
        OUT/.scenarios/)."""
        if not MIN_WORLDS <= int(n_worlds) <= RANGE_RUN_SEEDS:
            raise ValueError(f"--n-worlds / --max-worlds must lie in {MIN_WORLDS}..{RANGE_RUN_SEEDS}, got {n_worlds}")
        options = tuple(sorted(self.overrides.items()))
        fixed = [self._fixed(seed) for seed in range(int(n_worlds))]
        return {name: [RunTask(scenario, spec, seed, str(self.out), options, scenario.name, self.imports)
                       for seed, scenario in enumerate(fixed)] for name, (spec, _) in self.specs.items()}

    def _fixed(self, seed: int):
        record = self.out / ".scenarios" / f"{self.scenario.name}.{self.worlds}__seed{seed}.yaml"
        scenario = fixed_worlds(self.scenario, seed, self.worlds, path=record)
        write_text_atomic(record, yaml.safe_dump(scenario.document, sort_keys=False))  # a record; nothing reads it
        return scenario


def _cut(scenario, frames: int, out: Path):
    """The scenario with every segment cut to `frames` (`cut_mapping`), written to OUT/.scenarios/ and read back."""
    if frames < 2:
        raise ValueError(f"--frames must be an integer ≥ 2, got {frames}")
    mapping = cut_mapping(scenario, frames, name=f"{scenario.name}_{frames}f")
    path = write_text_atomic(out / ".scenarios" / f"{mapping['name']}.yaml", yaml.safe_dump(mapping, sort_keys=False))
    return load_scenario(path)


@dataclass
class Standing:
    """A contest's verdicts after n worlds: each learner's `Decision` and pairing, and how they were made."""

    contest: Contest
    n_worlds: int
    decisions: dict
    pairings: dict
    sequential: bool
    max_worlds: int | None

    @property
    def decided(self) -> bool:
        return all(d.decided for d in self.decisions.values())

    def line(self) -> str:
        """One line of the current verdicts: 'n = 10: adagrad better, partial undecided'."""
        return f"n = {self.n_worlds}: " + ", ".join(f"{name} {d.verdict}" for name, d in self.decisions.items())

    def record(self) -> dict:
        """contest.json: the fixed shape other tools read (differences are value − baseline_value; low/high the
        plain paired 95 % t interval), each row also naming its spec and the adjustment its verdict used."""
        c = self.contest
        rows = {}
        for name, decision in self.decisions.items():
            spec, origin = c.specs[name]
            rows[name] = {"n": decision.n, "mean": decision.mean, "low": decision.low, "high": decision.high,
                          "wilcoxon_p": decision.wilcoxon_p, "verdict": decision.verdict,
                          "worlds_needed": decision.worlds_needed, "per_world": self.pairings[name].units,
                          "spec": spec, "spec_origin": origin, "adjustment": decision.adjustment,
                          "decision_low": decision.decision_low, "decision_high": decision.decision_high,
                          "decision_alpha": decision.alpha, "left_out": self.pairings[name].note()}
        return {"scenario": c.scenario.name, "baseline": c.baseline, "metric": c.metric, "delta": c.delta,
                "alpha": c.alpha, "learners": rows, "baseline_spec": c.specs[c.baseline][0], "worlds": c.worlds,
                "n_worlds": self.n_worlds, "sequential": self.sequential, "max_worlds": self.max_worlds,
                "env_overrides": c.overrides}

    def table(self) -> str:
        """The Markdown table: learner, spec, n, Δ mean ± 95 % CI (t) paired, Wilcoxon p, verdict, worlds needed."""
        c = self.contest
        scale, unit = 100.0, "points"  # every summary metric is a share in [0, 1]
        family = len(self.decisions)
        how = (f"Holm over the {family} learners" if family > 1 else "one comparison") + (
            f", sequential boundary (α split over n ≤ {self.max_worlds})" if self.sequential else "")
        lines = [f"{c.scenario.name}, {c.metric}: each learner − {c.baseline} (`{c.specs[c.baseline][0]}`), paired "
                 f"by world over the {c.worlds} worlds of run seeds 0–{self.n_worlds - 1}; Δ in {unit} as "
                 f"mean ± 95 % CI (t), paired; verdicts at α = {c.alpha} ({how}), equivalence within "
                 f"{margin_label(scale * c.delta)}; worlds needed: n whose 95 % half-width is δ at the observed SD.", "",
                 "| learner | spec | n | Δ mean ± 95 % CI (t), paired | Wilcoxon p | verdict | worlds needed |",
                 "|---|---|---|---|---|---|---|"]
        for name, d in self.decisions.items():
            spec, origin = c.specs[name]
            cell = "—" if d.n < MIN_WORLDS else (f"{format_number(scale * d.mean, 2, signed=True)} ± "
                                                 f"{format_number(scale * (d.high - d.mean), 2)}")
            lines.append(f"| {name} | `{spec}` ({origin}) | {d.n} | {cell} | {p_value(d.wilcoxon_p)} | {d.verdict} "
                         f"| {d.worlds_needed if d.worlds_needed is not None else '—'} |")
        notes = [f"{name}: {p.note()}" for name, p in self.pairings.items() if p.note()]
        return "\n".join(lines + ([""] + notes if notes else []))


def p_value(p) -> str:
    """A p-value with two significant digits ('0.0031'), '—' when there is none."""
    return "—" if p is None or not np.isfinite(p) else f"{p:.2g}"


def standing(contest: Contest, tasks: dict, n_worlds: int, sequential: bool, max_worlds: int | None) -> Standing:
    """Pair each learner's finished runs with the baseline's (by run key) and decide the family."""
    def summaries(name):
        return [json.loads(t.summary_path.read_text()) for t in tasks[name][:n_worlds] if t.summary_path.exists()]

    def value(summary):
        return summary.get(contest.metric, float("nan"))

    baseline = summaries(contest.baseline)
    pairings = {name: pair_runs(summaries(name), baseline, value) for name in contest.learners}
    decisions = decide_family({name: p.differences for name, p in pairings.items()}, delta=contest.delta,
                              alpha=contest.alpha, sequential=sequential, max_n=max_worlds)
    return Standing(contest, n_worlds, decisions, pairings, sequential, max_worlds)


def run_contest(contest: Contest, n_worlds: int = 10, until_decided: bool = False, max_worlds: int | None = None,
                block: int = BLOCK, backend: str = "local", workers: int = 2, address: str | None = None,
                progress: bool = True) -> Standing:
    """Run (or read back) every learner and the baseline on n worlds and decide; with `until_decided`, add `block`
    worlds at a time until every verdict is decided or `max_worlds` is reached, every look judged by the
    sequential boundary over max_worlds. Writes contest.json/.md/.png after every look (a stopped contest keeps
    its last standing, and rerunning resumes)."""
    if until_decided and max_worlds is None:
        raise ValueError("--until-decided needs --max-worlds M (the most worlds the contest may use)")
    if until_decided and int(max_worlds) < int(n_worlds):
        raise ValueError(f"--max-worlds {max_worlds} is below --n-worlds {n_worlds}")
    if int(block) < 1:
        raise ValueError(f"block must be ≥ 1 world, got {block}")
    limit = int(max_worlds) if until_decided else int(n_worlds)
    tasks = contest.tasks(limit)
    n = int(n_worlds)
    while True:
        todo = [task for runs in tasks.values() for task in runs[:n]]
        sweep(todo, backend=backend, workers=workers, address=address, progress=progress,
              desc=f"contest {contest.scenario.name}, {n} worlds")
        result = standing(contest, tasks, n, until_decided, limit if until_decided else None)
        write_contest(result)
        if progress:
            tqdm.write(result.line())
        if not until_decided or result.decided or n >= limit:
            return result
        n = min(n + int(block), limit)


def write_contest(result: Standing) -> None:
    """OUT/contest.json, OUT/contest.md (the table) and OUT/contest.png, each written atomically."""
    out = result.contest.out
    write_text_atomic(out / "contest.json", json.dumps(result.record(), indent=1, allow_nan=True))
    write_text_atomic(out / "contest.md", result.table() + "\n\n![per-world differences](contest.png)\n")
    plot_contest(result, out / "contest.png")


def plot_contest(result: Standing, path) -> None:
    """Per-world differences: a point per world for each learner, its paired 95 % t interval, and ±δ shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = result.contest
    scale = 100.0
    names = list(result.decisions)
    fig, ax = plt.subplots(figsize=(max(5.0, 1.3 * len(names) + 2), 4))
    margin = scale * c.delta
    ax.axhspan(-margin, margin, color="#cccccc", alpha=0.5, label=margin_label(margin))
    ax.axhline(0, color="#555555", linewidth=0.8)
    rng = np.random.default_rng(0)  # jitter only, so points of equal value stay apart
    for k, name in enumerate(names):
        d, decision = scale * result.pairings[name].differences, result.decisions[name]
        ax.scatter(k + rng.uniform(-0.15, 0.15, len(d)), d, s=12, color="#1f77b4", alpha=0.7,
                   label="one world" if k == 0 else None)
        if decision.n >= MIN_WORLDS:
            ax.errorbar(k + 0.3, scale * decision.mean, yerr=[[scale * (decision.mean - decision.low)],
                                                               [scale * (decision.high - decision.mean)]],
                        fmt="o", color="#d62728", capsize=4, label="mean ± 95 % CI (t), paired" if k == 0 else None)
    ax.set_xticks(range(len(names)), [f"{n}\n{result.decisions[n].verdict} (n = {result.decisions[n].n})"
                                      for n in names], fontsize=8)
    ax.set_ylabel(f"{c.metric}: learner − {c.baseline} (points)")
    adjusted = (f"Holm over {len(names)} learners" if len(names) > 1 else "one comparison") + (
        f", sequential boundary over n ≤ {result.max_worlds}" if result.sequential else "")
    ax.set_title(f"{c.scenario.name}: per-world differences, {c.worlds} worlds; the plain interval drawn, "
                 f"verdicts at α = {c.alpha} after {adjusted}", fontsize=9)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    with atomic_open(path) as handle:
        fig.savefig(handle, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)


def margin_label(margin: float) -> str:
    """The equivalence margin in points as the table and the plot print it: '±δ = 1 point', '±δ = 0.5 points'."""
    return f"±δ = {margin:g} point{'' if margin == 1 else 's'}"
