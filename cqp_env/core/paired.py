"""Paired comparisons and their verdicts (docs/design.md "Fair comparisons"): two learners on the same worlds,
paired by the run key without its learner field, the per-world differences' mean, the 95 % Student-t interval,
a Wilcoxon signed-rank p-value beside it, how many worlds would resolve a difference of δ, and one verdict —
"better", "worse", "equivalent" or "undecided" — with Holm's step-down over a family of learners and a
boundary that stays valid when a caller stops at the first decided answer.

>>> from cqp_env.core.paired import decide
>>> decide([0.021, 0.018, 0.025, 0.019, 0.022], delta=0.01).verdict
'better'
"""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass

import numpy as np

from cqp_env.core.metrics import format_number
# scipy.stats is imported inside the functions that use it: it is slow to load (docs/design.md "Layers")

VERDICTS = ("better", "worse", "equivalent", "undecided")
ALPHA = 0.05  # the error rate of every verdict the project prints (two-sided 95 % intervals)
MIN_WORLDS = 2  # a t interval needs two differences


# ---------------------------------------------------------------------------------- pairing
def pairing_key(summary: dict) -> str:
    """What makes two runs comparable, as a digest: every field of the run key but the learner (the same scenario,
    run seed, worlds, env overrides and loss). Results older than the run key's fields fall back to the scenario,
    seed, world seeds, overrides and loss name."""
    fields = summary.get("key_fields")
    if fields is None:
        fields = {"scenario": summary.get("scenario"), "seed": summary.get("seed"),
                  "world_seeds": summary.get("world_seeds"), "env": summary.get("env_overrides") or {},
                  "loss": (summary.get("loss") or {}).get("digest")}
    else:
        fields = {k: v for k, v in fields.items() if k not in ("learner", "learner_source")}
    return hashlib.sha256(json.dumps(fields, sort_keys=True, default=str).encode()).hexdigest()[:16]


@dataclass
class Pairing:
    """Runs of a learner and a baseline matched world by world: `units` in run-seed order, each
    {"run_seed", "worlds", "value", "baseline_value"}; runs present for one side only are counted, not used."""

    units: list
    only_learner: int = 0
    only_baseline: int = 0

    @property
    def differences(self) -> np.ndarray:
        """value − baseline_value per paired world."""
        return np.array([u["value"] - u["baseline_value"] for u in self.units], dtype=np.float64)

    def note(self) -> str:
        """'' or what was left out: '2 runs of the learner without the baseline's left out'."""
        parts = [f"{k} run{'s' * (k != 1)} of {who} without a partner left out"
                 for k, who in ((self.only_learner, "the learner"), (self.only_baseline, "the baseline")) if k]
        return "; ".join(parts)


def pair_runs(runs, baseline_runs, value) -> Pairing:
    """Match two learners' run summaries (dicts, as the runner writes them) by `pairing_key`, never by position;
    `value(summary)` is the metric compared. Two runs of one side with the same key are a ValueError (the same
    world counted twice would narrow the interval falsely)."""
    def by_key(summaries, side):
        keyed = {}
        for summary in summaries:
            key = pairing_key(summary)
            if key in keyed:
                raise ValueError(f"two runs of the {side} on the same worlds (seed {summary.get('seed')}, "
                                 f"{summary.get('scenario')}): pairing needs one per world")
            keyed[key] = summary
        return keyed

    ours, theirs = by_key(runs, "learner"), by_key(baseline_runs, "baseline")
    shared = [k for k in ours if k in theirs]
    units = [{"run_seed": int(ours[k].get("seed", -1)), "worlds": [int(w) for w in ours[k].get("world_seeds") or []],
              "value": float(value(ours[k])), "baseline_value": float(value(theirs[k]))} for k in shared]
    units.sort(key=lambda u: (u["run_seed"], u["worlds"]))
    return Pairing(units, only_learner=len(ours) - len(shared), only_baseline=len(theirs) - len(shared))


# ---------------------------------------------------------------------------------- statistics
def t_interval(differences, level: float = 1 - ALPHA) -> tuple[float, float]:
    """The two-sided Student-t interval of the mean at `level` (t with n − 1 degrees of freedom); a point where
    the differences do not vary; (nan, nan) below two differences."""
    from scipy.stats import t

    d = np.asarray(differences, dtype=np.float64)
    if len(d) < MIN_WORLDS:
        return float("nan"), float("nan")
    mean, sd = float(d.mean()), float(d.std(ddof=1))
    half = float(t.ppf(0.5 + level / 2, len(d) - 1)) * sd / math.sqrt(len(d))
    return mean - half, mean + half


def wilcoxon_p(differences) -> float:
    """Two-sided Wilcoxon signed-rank p-value (scipy's default method); 1 when every difference is 0, NaN when
    there is none. Reported beside the t interval; verdicts use the interval."""
    from scipy.stats import wilcoxon

    d = np.asarray(differences, dtype=np.float64)
    if not len(d):
        return float("nan")
    if not np.any(d):
        return 1.0
    return float(wilcoxon(d).pvalue)


def worlds_needed(differences, delta: float, alpha: float = ALPHA) -> int | None:
    """How many worlds would resolve a difference of δ at the observed SD: the smallest n ≥ 2 whose two-sided
    (1 − α) t half-width t(1 − α/2, n − 1)·sd/√n is at most δ — the n at which an interval can exclude 0 for a
    true difference of δ, or, around 0, put the mean inside ±δ. 2 when the differences do not vary; None below
    two differences (no SD to go by)."""
    from scipy.stats import norm, t

    d = np.asarray(differences, dtype=np.float64)
    if len(d) < MIN_WORLDS:
        return None
    sd = float(d.std(ddof=1))
    if sd == 0:
        return MIN_WORLDS
    # t's quantile exceeds the normal's, so the normal's n is a lower bound; a few steps up reach the t's
    n = max(MIN_WORLDS, math.ceil((float(norm.ppf(1 - alpha / 2)) * sd / delta) ** 2))
    while float(t.ppf(1 - alpha / 2, n - 1)) * sd / math.sqrt(n) > delta:
        n += 1
    return n


def t_p_value(differences) -> float:
    """Two-sided one-sample t-test p-value of the mean difference against 0 (0 where the differences are one
    non-zero value, 1 where all are 0, NaN below two)."""
    from scipy.stats import t

    d = np.asarray(differences, dtype=np.float64)
    if len(d) < MIN_WORLDS:
        return float("nan")
    sd = float(d.std(ddof=1))
    if sd == 0:
        return 1.0 if d[0] == 0 else 0.0
    statistic = float(d.mean()) / (sd / math.sqrt(len(d)))
    return float(2 * t.sf(abs(statistic), len(d) - 1))


# ---------------------------------------------------------------------------------- verdicts
@dataclass(frozen=True)
class Decision:
    """A verdict and what it rests on. `low`/`high` are the plain fixed-n 95 % t interval of the mean
    difference; `decision_low`/`decision_high` the interval the verdict used (wider under a sequential or
    multiplicity adjustment, which `adjustment` names)."""

    verdict: str
    n: int
    mean: float
    low: float
    high: float
    decision_low: float
    decision_high: float
    alpha: float           # the level the verdict's two-sided test ran at, after any adjustment
    delta: float
    worlds_needed: int | None
    wilcoxon_p: float
    adjustment: str = ""

    @property
    def decided(self) -> bool:
        return self.verdict != "undecided"

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def look_alpha(alpha: float, sequential: bool, max_n: int | None) -> float:
    """The level of one look: α itself for a fixed n; under optional stopping α split evenly over every n a
    caller may look at, 2 ≤ n ≤ max_n (a Bonferroni union bound, see `decide`)."""
    if not sequential:
        return alpha
    if max_n is None or int(max_n) < MIN_WORLDS:
        raise ValueError(f"sequential=True needs max_n ≥ {MIN_WORLDS} (the most worlds a caller will look at), "
                         f"got {max_n!r}")
    return alpha / (int(max_n) - MIN_WORLDS + 1)


def decide(differences, *, delta: float, alpha: float = ALPHA, sequential: bool = False, max_n: int | None = None,
           adjustment: str = "") -> Decision:
    """The verdict on per-world differences (learner − baseline, in the metric's own units; δ = 0.01 is one point
    of accuracy).

    - "better" / "worse": the two-sided (1 − α) t interval of the mean excludes 0 (this wins over equivalence);
    - "equivalent": two one-sided tests at level α put the mean within ±δ, i.e. the (1 − 2α) t interval lies
      inside (−δ, δ); differences that are 0 on every world are equivalent;
    - "undecided": neither, or fewer than two differences.

    With `sequential=True` a caller may call it after every new world up to `max_n` and stop at the first decided
    answer. The boundary splits α evenly over every n ≤ max_n a look could happen at: each look tests at
    α' = α / (max_n − 1). By the union (Bonferroni) bound the chance that any look, on any schedule of looks,
    declares a false difference is at most Σ α' = α — the simplest valid rule for optional stopping (it pays with
    wider intervals; cf. the time-uniform confidence sequences of Howard, Ramdas, McAuliffe and Sekhon, Ann.
    Statist. 49(2), 2021, which are tighter for long streams but need more than 30 looks to gain). Equivalence
    uses the same α'. `alpha` may itself be a Holm-adjusted level (`decide_family`), named in `adjustment`.
    """
    if not (isinstance(delta, (int, float)) and delta > 0 and math.isfinite(delta)):
        raise ValueError(f"delta must be a positive number in the metric's units, got {delta!r}")
    if not 0 < alpha < 0.5:
        raise ValueError(f"alpha must lie in (0, 0.5), got {alpha!r}")
    d = np.asarray(differences, dtype=np.float64).ravel()
    if not np.all(np.isfinite(d)):
        raise ValueError(f"differences must be finite numbers, got {d.tolist()!r:.120}")
    if sequential and len(d) > int(max_n or 0) >= MIN_WORLDS:
        raise ValueError(f"{len(d)} differences but max_n = {max_n}: a sequential contest may not look past max_n")
    level = look_alpha(alpha, sequential, max_n)
    notes = [a for a in (adjustment, f"sequential: α split over n ≤ {max_n} (α per look {level:.2g})"
                         if sequential else "") if a]
    n = len(d)
    mean = float(d.mean()) if n else float("nan")
    low, high = t_interval(d)
    common = dict(n=n, mean=mean, low=low, high=high, delta=float(delta), alpha=float(level),
                  worlds_needed=worlds_needed(d, delta), wilcoxon_p=wilcoxon_p(d), adjustment="; ".join(notes))
    if n < MIN_WORLDS:
        return Decision("undecided", decision_low=float("nan"), decision_high=float("nan"), **common)
    dlow, dhigh = t_interval(d, 1 - level)
    if dlow > 0 or dhigh < 0:
        verdict = "better" if dlow > 0 else "worse"
    else:
        elow, ehigh = t_interval(d, 1 - 2 * level)
        verdict = "equivalent" if -delta < elow and ehigh < delta else "undecided"
    return Decision(verdict, decision_low=dlow, decision_high=dhigh, **common)


def decide_family(differences: dict, *, delta: float, alpha: float = ALPHA, sequential: bool = False,
                  max_n: int | None = None) -> dict:
    """{name: Decision} for several learners against one baseline, with the family-wise rate of false
    "better"/"worse" held at α by Holm's step-down (Holm, Scand. J. Statist. 6, 1979): the learners are taken
    in order of their t-test p-value, the k-th (of m) tested at α/(m − k + 1) until one is not decided a
    difference; from there on no difference is declared, and equivalence is tested at α/m (Bonferroni)."""
    names = list(differences)
    m = len(names)
    order = sorted(names, key=lambda name: (np.nan_to_num(t_p_value(differences[name]), nan=2.0), name))
    result, stepping = {}, True
    for k, name in enumerate(order):
        if stepping:
            level = alpha / (m - k)
            decision = decide(differences[name], delta=delta, alpha=level, sequential=sequential, max_n=max_n,
                              adjustment=f"Holm over {m}: step {k + 1}, α = {level:.3g}" if m > 1 else "")
            stepping = decision.verdict in ("better", "worse")
        if not stepping:
            level = alpha / m
            decision = decide(differences[name], delta=delta, alpha=level, sequential=sequential, max_n=max_n,
                              adjustment=f"Holm over {m}: stopped before it, equivalence at α = {level:.3g}"
                              if m > 1 else "")
        result[name] = decision
    return {name: result[name] for name in names}


def verdict_phrase(decision: Decision, unit: str = "points", scale: float = 100.0) -> str:
    """One line of a verdict for tables and sentences: 'better (+2.1, 95 % CI (t) +1.2 to +3.0 points, n = 20)'."""
    if decision.n < MIN_WORLDS:
        return f"{decision.verdict} (n = {decision.n})"
    return (f"{decision.verdict} ({scale * decision.mean:+.1f}, 95 % CI (t) {scale * decision.low:+.1f} to "
            f"{scale * decision.high:+.1f} {unit}, paired, n = {decision.n})")


DIFFERENCE_LABEL = "Δ mean (95 % CI (t), paired) and verdict"  # what a `difference_cell` holds, for headers


def difference_cell(decision: Decision, digits: int = 3) -> str:
    """A table cell of a paired difference and its verdict: '+0.031 (+0.012 to +0.050) better'; below two
    differences the one difference and the verdict ('+0.031 undecided'), '—' with none."""
    if decision.n == 0:
        return "—"
    mean = format_number(decision.mean, digits, signed=True)
    if decision.n < MIN_WORLDS:
        return f"{mean} {decision.verdict}"
    low, high = (format_number(v, digits, signed=True) for v in (decision.low, decision.high))
    return f"{mean} ({low} to {high}) {decision.verdict}"


def decided_count(verdicts) -> str:
    """How many of some verdicts (strings, `Decision.verdict`) are decided, and which way: '3 of 10 decided
    (2 better, 1 worse)'."""
    verdicts = list(verdicts)
    ways = [f"{verdicts.count(v)} {v}" for v in VERDICTS[:3] if v in verdicts]
    decided = len(verdicts) - verdicts.count("undecided")
    return f"{decided} of {len(verdicts)} decided" + (f" ({', '.join(ways)})" if ways else "")
