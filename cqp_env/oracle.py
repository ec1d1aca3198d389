"""The hindsight oracle of docs/design.md "Headroom and regret": the best fixed Θ for a segment, fitted from its
ground truth, and the loss oracle, the Θ a local fit of the scenario's own loss reaches from Θ = 1.

`fit_oracle` descends a differentiable surrogate of accuracy through the loss's reverse pass: the squared
error of μ against the one-hot true class. That is l_agree of Eq. 4.6 with every superpixel's reference
label set to its ground truth (λ = 1 for the six classes, 0 for `unknown`; α = 0, λ_l = 0), taken per
superpixel, plus a small regulariser reg·‖exp Θ‖² that pins Θ's free scale. Adam runs on mini-batches of
an evenly spaced subset of the segment's frames, from Θ = 1 and a few perturbed starts; of each descent
the checkpoint of highest accuracy on the fitted frames is kept, and the winner is the candidate (Θ = 1
itself included) whose CQP labels score the highest accuracy over ALL the segment's frames. It is chosen
on the frames it is scored on, by design: a hindsight bound, not a learner.

`loss_oracle` runs the same descent on the env's loss (its weights, pairwise form and iterations; the
mean of the per-frame loss the env reports) from Θ = 1 alone. Beside the oracle it tells "the loss points
the wrong way" (its accuracy below the frozen Θ's) from "the learner does not follow the loss" (a learner
below it). `segment_signal` adds the segment's signal quality (cqp_env.signal_quality): the references
against ground truth, the loss oracle's share of the headroom and how well the loss ranks Θs by accuracy.

Segment scores are means over frames of the per-frame scores of cqp_env.core.metrics (size-weighted
superpixels, or pixels where label images exist), as run summaries average them. The default budget
(`OracleBudget`) takes about a minute for 300 frames of m = 1600 (docs/oracle.md).

>>> from cqp_env.crf import random_problem
>>> problems = [random_problem(200, seed=s, bias=[0, 0, 0, 1.5, 0, 0, 0]) for s in range(4)]
>>> fit = fit_oracle(problems, budget=OracleBudget(steps=20, restarts=1))
>>> bool(fit.accuracy > fit.frozen.accuracy)
True
"""
from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

import learners
from cqp_env.core.classes import N_CLASSES, N_THETA, UNKNOWN, initial_theta
from cqp_env.crf import LossWeights, loss, loss_and_grad, solve_relaxed
from cqp_env.online.env import SegmentationStream
from cqp_env.core.metrics import class_weights, scores
from cqp_env.core.storage import keyed_result, write_text_atomic
from cqp_env.online.run_key import run_key
from cqp_env.signal_quality import LINE_POINTS, headroom_share, rank_agreement, reference_quality, sample_thetas


@dataclass(frozen=True)
class OracleBudget:
    """How hard the oracles search: frames fitted, mini-batch size, Adam steps per start, starts, step size."""

    fit_frames: int = 60     # evenly spaced frames the descent sees (every frame is scored)
    batch: int = 5           # frames per Adam step
    steps: int = 300         # Adam steps per start; the step size is cosine-decayed from lr to 0
    checkpoints: int = 10    # fit_oracle: Θ along each descent scored on the fitted frames, the best kept
    restarts: int = 3        # perturbed starts exp(spread·N(0, 1)) besides Θ = 1
    spread: float = 0.5
    lr: float = 0.05         # Adam's first step size, about lr per component
    reg: float = 1e-4        # surrogate regulariser, beside a per-superpixel mean squared error in [0, 2]

    def __post_init__(self):
        for name, low in (("fit_frames", 1), ("batch", 1), ("steps", 1), ("checkpoints", 1), ("restarts", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f"OracleBudget.{name} must be an integer ≥ {low}, got {value!r}")
        for name in ("spread", "lr", "reg"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0) or (name == "lr" and value == 0):
                raise ValueError(f"OracleBudget.{name} must be a finite number ≥ 0 (lr > 0), got {value!r}")

    def ticks(self, frames: int) -> int:
        """Progress ticks of fit_oracle, loss_oracle and loss_ranking together on a segment of `frames` frames."""
        descents, scorings = self.restarts + 2, self.restarts + 3  # + the loss oracle; + Θ = 1
        checkpoints = -(-self.steps // max(1, self.steps // self.checkpoints))
        ranked = LINE_POINTS * (self.restarts + 1)  # the Θs signal_quality.sample_thetas draws
        fitted = ((self.restarts + 1) * checkpoints + ranked) * min(frames, self.fit_frames)
        return descents * self.steps + scorings * frames + fitted


@dataclass
class OracleFit:
    """A fixed Θ and how it scores on the segment's frames: means over frames, and per frame."""

    theta: np.ndarray
    accuracy: float
    macro_f1: float
    frame_accuracy: list
    objective: float     # fit_oracle: the surrogate on the fitted frames; loss_oracle: the mean env loss
    restarts: list = field(default_factory=list)  # fit_oracle, one per start: start, theta, objective, accuracy, macro_f1
    frozen: "OracleFit | None" = None              # fit_oracle: Θ = 1, scored the same way


def score(problems, theta, truth=None, pairwise="constant", iterations=25, bar=None):
    """(mean accuracy, mean macro F1, per-frame accuracies) of the CQP's labels under Θ, as the env scores
    them; `truth` holds each frame's class_weights (default: from gt and size)."""
    accuracy, macro_f1 = [], []
    for k, problem in enumerate(problems):
        weights = class_weights(problem) if truth is None else truth[k]
        labels = solve_relaxed(problem, theta, pairwise=pairwise, max_iter=iterations).labels
        frame = scores(weights.T @ np.eye(N_CLASSES)[labels]) if weights.any() else {}
        accuracy.append(frame.get("accuracy", float("nan")))
        macro_f1.append(frame.get("macro_f1", float("nan")))
        if bar is not None:
            bar.update()
    return _mean(accuracy), _mean(macro_f1), accuracy


def surrogate_problem(problem):
    """A copy of a FrameProblem whose reference labels are its ground truth (agree = gt, no differ sets)."""
    return dataclasses.replace(problem, agree=problem.gt.copy(), differ=np.zeros_like(problem.differ))


def surrogate(problems, theta, reg=OracleBudget.reg, pairwise="constant", iterations=25):
    """(value, ∇Θ) of the oracle's surrogate on surrogate problems: the mean over superpixels whose ground
    truth is one of the six classes of ‖μ_k − e_{gt_k}‖², plus reg·‖exp Θ‖²."""
    counted = max(1, sum(int(np.count_nonzero((p.agree >= 0) & (p.agree != UNKNOWN))) for p in problems))
    lam = tuple(0.0 if c == UNKNOWN else 1.0 for c in range(N_CLASSES))
    weights = LossWeights(alpha=(0.0,) * N_CLASSES, lam=lam, lam_laser=0.0, reg=reg * counted)
    value, grad = loss_and_grad(problems, theta, weights=weights, pairwise=pairwise, iterations=iterations)
    return value / counted, grad / counted


def mean_env_loss(problems, theta, weights, pairwise="constant", iterations=25, grad=True):
    """The env's per-frame loss (each frame with the whole regulariser) averaged over frames, and its ∇Θ."""
    n = len(problems)
    summed = dataclasses.replace(weights, reg=weights.reg * n)  # Σ_frames (data + reg) in one call
    if not grad:
        return loss(problems, theta, weights=summed, pairwise=pairwise, iterations=iterations) / n
    value, gradient = loss_and_grad(problems, theta, weights=summed, pairwise=pairwise, iterations=iterations)
    return value / n, gradient / n


def descend(objective, problems, theta0, budget: OracleBudget, rng, bar=None):
    """Adam from Θ0 on mini-batches of `problems` (shuffled, each frame once per pass) for budget.steps steps,
    the step size cosine-decayed to 0 so that the descent settles; yields Θ after every
    budget.steps // budget.checkpoints steps, the last Θ last. `bar` ticks per step."""
    optimiser = learners.make("adam", lr=budget.lr)
    theta = np.array(theta0, dtype=np.float64)
    optimiser.reset(theta)
    size, every = min(budget.batch, len(problems)), max(1, budget.steps // budget.checkpoints)
    queue = []
    for step in range(budget.steps):
        if len(queue) < size:
            queue = list(rng.permutation(len(problems))) + queue
        value, grad = objective([problems[queue.pop()] for _ in range(size)], theta)
        decay = 0.5 * (1.0 + np.cos(np.pi * step / budget.steps))
        theta = theta + decay * optimiser.step({"theta": theta, "grad": grad, "loss": value})
        if bar is not None:
            bar.update()
        if (step + 1) % every == 0 or step + 1 == budget.steps:
            yield theta


def fit_oracle(problems, truth=None, *, pairwise="constant", iterations=25, budget=None, seed=0,
               bar=None) -> OracleFit:
    """The best fixed Θ for these frames found from their ground truth (module docstring), with Θ = 1 in
    `frozen`. It is chosen by accuracy on the same frames it is scored on: a hindsight bound, by design."""
    budget = budget or OracleBudget()
    rng = np.random.default_rng(seed)
    chosen = fit_subset(len(problems), budget.fit_frames)
    fitted = [surrogate_problem(problems[i]) for i in chosen]
    starts = [initial_theta()] + [np.exp(budget.spread * rng.standard_normal(N_THETA)) for _ in range(budget.restarts)]

    def objective(batch, theta):
        return surrogate(batch, theta, budget.reg, pairwise, iterations)

    def candidate(theta):
        return OracleFit(theta, *score(problems, theta, truth, pairwise, iterations, bar), objective(fitted, theta)[0])

    def fitted_accuracy(theta):
        return score(fitted, theta, None if truth is None else [truth[i] for i in chosen], pairwise, iterations, bar)[0]

    frozen = best = candidate(initial_theta())  # Θ = 1 is a candidate: the oracle is never below it
    restarts = []
    for start in starts:
        checkpoints = list(descend(objective, fitted, start, budget, rng, bar))
        fit = candidate(max(checkpoints[::-1], key=fitted_accuracy))  # ties go to the later Θ
        restarts.append({"start": start.tolist(), "theta": fit.theta.tolist(), "objective": fit.objective,
                         "accuracy": fit.accuracy, "macro_f1": fit.macro_f1})
        if np.isfinite(fit.accuracy) and not fit.accuracy <= best.accuracy:
            best = fit
    return dataclasses.replace(best, restarts=restarts, frozen=frozen)


def loss_oracle(problems, weights: LossWeights | None = None, truth=None, *, pairwise="constant",
                iterations=25, budget=None, seed=0, bar=None) -> OracleFit:
    """The Θ a local fit of the env's loss reaches from Θ = 1 (fit_oracle's descent, one start); its
    `objective` is the mean per-frame env loss over all the frames."""
    budget = budget or OracleBudget()
    weights = weights or LossWeights()
    rng = np.random.default_rng(seed)
    fitted = [problems[i] for i in fit_subset(len(problems), budget.fit_frames)]

    def objective(batch, theta):
        return mean_env_loss(batch, theta, weights, pairwise, iterations)

    *_, theta = descend(objective, fitted, initial_theta(), budget, rng, bar)
    return OracleFit(theta, *score(problems, theta, truth, pairwise, iterations, bar),
                     mean_env_loss(problems, theta, weights, pairwise, iterations, grad=False))


def loss_ranking(problems, oracle_theta, weights: LossWeights, truth=None, *, pairwise="constant", iterations=25,
                 budget=None, seed=0, bar=None) -> dict:
    """How well the env's loss ranks Θs by accuracy: Spearman's ρ (signal_quality.rank_agreement) over the Θs of
    signal_quality.sample_thetas (budget.restarts perturbations of budget.spread around each line point),
    each scored and its loss taken on the oracle's fitted frames."""
    budget = budget or OracleBudget()
    chosen = fit_subset(len(problems), budget.fit_frames)
    fitted = [problems[i] for i in chosen]
    fitted_truth = None if truth is None else [truth[i] for i in chosen]
    thetas = sample_thetas(initial_theta(), oracle_theta, budget.restarts, budget.spread, np.random.default_rng(seed))
    losses = [mean_env_loss(fitted, theta, weights, pairwise, iterations, grad=False) for theta in thetas]
    accuracies = [score(fitted, theta, fitted_truth, pairwise, iterations, bar)[0] for theta in thetas]
    return {"thetas": len(thetas), "frames": len(fitted), "spearman": rank_agreement(losses, accuracies)}


def segment_signal(problems, oracle: OracleFit, local: OracleFit, weights: LossWeights, truth=None, **ranking) -> dict:
    """A segment's signal quality (docs/oracle.md): its references against ground truth, the loss oracle's share
    of the headroom and the loss's ranking of Θs (`loss_ranking`, which takes `ranking`'s keywords)."""
    truth = [class_weights(p) for p in problems] if truth is None else truth
    return {"references": reference_quality(problems, truth),
            "headroom_share": headroom_share(oracle.frozen.accuracy, oracle.accuracy, local.accuracy),
            "ranking": loss_ranking(problems, oracle.theta, weights, truth, **ranking)}


def fit_subset(n: int, count: int) -> np.ndarray:
    """`count` evenly spaced indices of n frames (all of them when n ≤ count)."""
    if n <= count:
        return np.arange(n)
    return np.linspace(0, n - 1, count).round().astype(int)  # steps > 1 apart: distinct


def _mean(values) -> float:
    values = np.asarray(values, dtype=np.float64)
    return float(np.nanmean(values)) if np.any(np.isfinite(values)) else float("nan")


def oracle_key(env, budget, seed: int) -> str:
    """The key of an oracle file: a run's key (cqp_env.online.run_key: the scenario as cut, its worlds, the env
    options and loss, the models) with the oracle's budget in the learner's place; `env` not yet reset."""
    return run_key(env, f"oracle {budget!r}", seed)["digest"]


def current_oracle_file(path, scenario, seed=0, env_options=None, cache_dir=None, budget=None) -> bool:
    """Whether `path` holds the oracle of this scenario, run seed, env options and budget. A file of another
    setting (another frame count, world, loss, model or budget) or an unreadable one is set aside, as a stale
    run is (`keyed_result`), so that the caller refits; the key is only computed when there is a file."""
    if not Path(path).exists():
        return False
    env = SegmentationStream(scenario, cache_dir=cache_dir, **(env_options or {}))
    digest = oracle_key(env, budget or OracleBudget(), seed)
    return keyed_result(path, digest, then="it is refitted") is not None


def oracle_frame_accuracy(oracle: dict, which: str = "oracle") -> np.ndarray:
    """Per-frame accuracy of an oracle file's Θ (or `frozen`, `loss_oracle`) over the whole stream."""
    return np.concatenate([np.asarray(s["frame_accuracy"][which], dtype=np.float64) for s in oracle["segments"]])


def write_oracle_file(path, scenario, seed=0, env_options=None, cache_dir=None, budget=None, progress=True) -> dict:
    """Fit `scenario_oracles` and write them to `path` as JSON, atomically; returns the oracle file's content."""
    result = scenario_oracles(scenario, seed, env_options, cache_dir=cache_dir, budget=budget, progress=progress)
    write_text_atomic(Path(path), json.dumps(result, indent=1, allow_nan=True))
    return result


def scenario_oracles(scenario, seed=0, env_options=None, cache_dir=None, budget=None, progress=True, only=None) -> dict:
    """The oracle file of one scenario and run seed (docs/oracle.md): per segment, Θ = 1, the oracle and the
    loss oracle, on the frames the env streams for that seed (the env's own ScenarioFrames). `only` (segment
    indices) fits those segments alone, each as in the whole file: a Ray job fits one and the driver gathers them."""
    budget = budget or OracleBudget()
    env = SegmentationStream(scenario, cache_dir=cache_dir, **(env_options or {}))
    key = oracle_key(env, budget, seed)
    env.reset(seed=int(seed))
    scenario, frames, options, weights = env.scenario, env.scenario_frames, env.options, env.loss_weights
    solver = {"pairwise": options.pairwise, "iterations": options.iterations}
    first = 0
    segments = []
    for k, segment in enumerate(scenario.segments):
        indices = range(first, first + segment.frames)
        first += segment.frames
        if only is not None and k not in only:
            continue
        with tqdm(total=segment.frames + budget.ticks(segment.frames), desc=f"oracle {scenario.name}: segment {segment.name}, world {frames.world_seeds[k]}",
                  unit="step", disable=not progress, dynamic_ncols=True) as bar:
            problems, truth = [], []
            for index in indices:
                frame = frames.frame(index)
                truth.append(class_weights(frame.problem, frame.pixel_labels))
                problems.append(dataclasses.replace(frame.problem, superpixels=None))  # scored from truth
                bar.update()
            oracle = fit_oracle(problems, truth, budget=budget, seed=(int(seed), k), bar=bar, **solver)
            local = loss_oracle(problems, weights, truth, budget=budget, seed=(int(seed), k), bar=bar, **solver)
            signal = segment_signal(problems, oracle, local, weights, truth, budget=budget, seed=(int(seed), k, 1),
                                    bar=bar, **solver)
        segments.append({
            "name": segment.name, "frames": segment.frames, "world_seed": int(frames.world_seeds[k]),
            "frame_accuracy": {"oracle": oracle.frame_accuracy, "frozen": oracle.frozen.frame_accuracy,
                               "loss_oracle": local.frame_accuracy},
            "frozen": {"accuracy": oracle.frozen.accuracy, "macro_f1": oracle.frozen.macro_f1,
                       "loss": mean_env_loss(problems, initial_theta(), weights, grad=False, **solver),
                       "surrogate": oracle.frozen.objective},
            "oracle": {"accuracy": oracle.accuracy, "macro_f1": oracle.macro_f1, "theta": oracle.theta.tolist(),
                       "surrogate": oracle.objective, "restarts": oracle.restarts},
            "loss_oracle": {"accuracy": local.accuracy, "macro_f1": local.macro_f1, "theta": local.theta.tolist(),
                            "loss": local.objective},
            "signal": signal,
        })
    return {"scenario": scenario.name, "seed": int(seed), "key": key, "env_overrides": dict(env_options or {}),
            "env_options": dataclasses.asdict(options), "budget": dataclasses.asdict(budget),
            "loss": {"weights": dataclasses.asdict(weights), **solver},
            "stand_ins": [{"segment": s, "kitti": str(k), "stand_in": str(t)} for s, k, t in frames.substitutions],
            "segments": segments}
