"""Tuning the self-supervised loss as §4.4.1 did: a budgeted search over the loss weights and the learner's
η, δ and v on training worlds, the chosen setting scored on training worlds the search never saw.

The thesis chose α and λ by a grid search, fine-tuned them by hand on labelled images of drive_0091 and set
η from the training set. Here the search is Optuna's TPE sampler over

| parameter | range | |
|---|---|---|
| α_p (l_differ), p = six classes | [0, 10] | `unknown` stays 0 |
| λ_p (l_agree), p = six classes | [0, 5] | `unknown` stays 0 |
| reg (Eq. 4.10) | [1e-3, 10], log | |
| reg_share | step, window, seen | how a per-frame step carries the regulariser |
| lr (η) of adagrad-reset | [3e-3, 0.5], log | |
| delta (δ) of adagrad-reset | [1e-4, 0.05], log | the reset threshold |
| v of adagrad-reset | 2 … 30 | steps below δ before a reset |

λ_l is not searched: l_laser is 0 under the CQP. The first trial is Table 4.1 with `reg_share: window` and
the thesis's η = 0.037 (δ = 0.002, v = 10), so the search starts from the thesis and records its score.

The objective of a setting is the mean prequential accuracy (cqp_env.online.env: each frame segmented with the Θ
learned before it) over every frame adagrad-reset reaches, over the training scenarios × the choosing run
seeds (run seed k gives segment i the world 1000 + 10·k + i). The best trial is then scored on the held-out
run seeds, beside the thesis's setting and the frozen Θ = 1 on the same worlds.

Trials run in parallel on a local process pool (one thread each) or as Ray jobs (`backend="ray"`,
cqp_env.runs.ray_backend: each trial's score comes back as a value); the study lives on the driver in an Optuna
journal file beside the output (`<out>.journal`), so an interrupted search resumes where it stopped.
"""
from __future__ import annotations

import dataclasses
import datetime
import functools
import os
import time
import warnings
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from tqdm import tqdm
from threadpoolctl import threadpool_limits

from cqp_env.core.classes import CLASS_NAMES, N_CLASSES
from cqp_env.crf.loss import REG_SHARES, LossWeights
from cqp_env.crf.loss_file import BUILT_IN, resolve_loss, weights_mapping, write_loss_file
from cqp_env.scenarios import load_scenario
from cqp_env.core.storage import write_text_atomic
import learners
from cqp_env.online.env import SegmentationStream
from cqp_env.online.scenario_frames import default_cache_dir
from cqp_env.runs import ray_backend
from cqp_env.runs.frame_sets import world_frame_sets
from cqp_env.runs.runner import run_episode
# optuna and torch are imported inside the functions that use them: each takes seconds to load and `cqp-env --help` must not pay for it

SEARCHED_CLASSES = CLASS_NAMES[:-1]  # `unknown` keeps weight 0
RANGES = {"alpha": (0.0, 10.0), "lam": (0.0, 5.0), "reg": (1e-3, 10.0), "lr": (3e-3, 0.5),
          "delta": (1e-4, 0.05), "v": (2, 30)}
LEARNER = "adagrad-reset"
THESIS_LEARNER = {"lr": 0.037, "delta": 0.002, "v": 10}  # Algorithm 6's η, the reset rule as shipped before
CHOOSE_SEEDS = tuple(range(10, 18))  # worlds 1100–1179 of the training range
SCORE_SEEDS = tuple(range(20, 28))   # worlds 1200–1279, held out from the search
STUDY = "tune-loss"
# the hyperparameter that sets the step of a learner without `lr`: COCOB's bet cap α, vSGD's rate cap
RATE_KEYS = {"cocob": "alpha", "vsgd": "lr_max"}
_ENVS = {}  # (scenario file, name, worlds, cache folder) -> SegmentationStream, per process


@dataclass(frozen=True)
class Setting:
    """What one trial runs: the loss weights and the learner spec."""

    weights: LossWeights
    learner: str


class LossSearch:
    """The loss tuning: α, λ, reg, reg_share and adagrad-reset's lr, delta, v, from Table 4.1 and the thesis's η."""

    start = "thesis"  # what the first trial is, and the name of its held-out score
    label = "tune-loss"  # the progress bar's name
    attributes: dict = {}  # what, beyond scenarios and worlds, tells this search's journal from another's

    def first(self) -> dict:
        """Table 4.1 with one regulariser per window and the thesis's η, as search parameters."""
        thesis = BUILT_IN["thesis"]
        params = {f"alpha_{name}": thesis.alpha[p] for p, name in enumerate(SEARCHED_CLASSES)}
        params.update({f"lam_{name}": thesis.lam[p] for p, name in enumerate(SEARCHED_CLASSES)})
        params.update(reg=thesis.reg, reg_share=thesis.reg_share, **THESIS_LEARNER)
        return params

    def suggest(self, trial) -> dict:
        """Draw one setting's parameters from the search space (module docstring)."""
        for term in ("alpha", "lam"):
            for name in SEARCHED_CLASSES:
                trial.suggest_float(f"{term}_{name}", *RANGES[term])
        trial.suggest_float("reg", *RANGES["reg"], log=True)
        trial.suggest_categorical("reg_share", REG_SHARES)
        _suggest_reset_rule(trial, RANGES["lr"])
        return trial.params

    def setting(self, params: dict) -> Setting:
        """The loss weights (λ_l as in Table 4.1) and the adagrad-reset spec of a trial's parameters."""
        def per_class(term):
            tail = (0.0,) * (N_CLASSES - len(SEARCHED_CLASSES))
            return tuple(float(params[f"{term}_{name}"]) for name in SEARCHED_CLASSES) + tail

        weights = dataclasses.replace(BUILT_IN["thesis"], alpha=per_class("alpha"), lam=per_class("lam"),
                                      reg=float(params["reg"]), reg_share=params["reg_share"])
        return Setting(weights, _learner_spec(LEARNER, params))


class LearnerSearch:
    """A learner's own rate (and adagrad-reset's δ and v) under a fixed loss, from the learner's defaults:
    docs/design.md "Fair comparisons" gives every learner the same budget under each loss. The rate (`RATE_KEYS`) is
    searched over [default/30, default·30] on a log scale."""

    start = "defaults"

    def __init__(self, learner: str, loss: str):
        if learner not in learners.available():
            raise ValueError(f"--learner {learner!r}: unknown learner; available: {', '.join(learners.available())}")
        self.defaults = learners.make(learner).hyper
        self.rate = RATE_KEYS.get(learner, "lr")
        if self.rate not in self.defaults:
            raise ValueError(f"--learner {learner!r} has no rate to tune (its hyperparameters: "
                             f"{', '.join(self.defaults) or 'none'})")
        self.learner, self.loss = learner, resolve_loss(loss)
        self.attributes = {"learner": learner, "loss": self.loss.name, "loss_digest": self.loss.digest}
        self.label = f"tune {learner} ({self.loss.name} loss)"

    def first(self) -> dict:
        return {k: self.defaults[k] for k in (self.rate, "delta", "v") if k in self.defaults}

    def suggest(self, trial) -> dict:
        rate = (self.defaults[self.rate] / 30, self.defaults[self.rate] * 30)
        if self.learner == LEARNER:
            _suggest_reset_rule(trial, rate)
        else:
            trial.suggest_float(self.rate, *rate, log=True)
        return trial.params

    def setting(self, params: dict) -> Setting:
        return Setting(self.loss.weights, _learner_spec(self.learner, params, self.rate))


def _suggest_reset_rule(trial, rate):
    """adagrad-reset's lr in `rate` (log), δ and v in RANGES."""
    trial.suggest_float("lr", *rate, log=True)
    trial.suggest_float("delta", *RANGES["delta"], log=True)
    trial.suggest_int("v", *RANGES["v"])


def _learner_spec(name: str, params: dict, rate: str = "lr") -> str:
    """NAME:RATE=…[,delta=…,v=…] from a trial's parameters."""
    spec = f"{name}:{rate}={params[rate]:.6g}"
    if "delta" in params:
        spec += f",delta={params['delta']:.6g},v={int(params['v'])}"
    return spec


def episode_accuracies(scenario, setting: Setting, seed: int, cache_dir=None) -> list:
    """Prequential accuracy of every frame the learner reaches on one scenario and run seed."""
    key = (str(scenario.path), scenario.name, scenario.worlds, None if cache_dir is None else str(cache_dir))
    env = _ENVS.get(key)
    if env is None:  # one env per scenario and process: its frame sources are opened once
        env = _ENVS[key] = SegmentationStream(scenario, cache_dir=cache_dir, reward="before")  # reward unused
    env.set_loss("thesis", weights_mapping(setting.weights))
    rows, _ = run_episode(env, learners.make_from_spec(setting.learner), seed)
    return [row["accuracy"] for row in rows if "accuracy" in row]


def score(scenarios, setting: Setting, seeds, cache_dir=None) -> float:
    """Mean prequential accuracy over all frames reached, over scenarios × run seeds (the objective)."""
    accuracies = [a for scenario in scenarios for seed in seeds
                  for a in episode_accuracies(scenario, setting, seed, cache_dir)]
    if not accuracies:
        raise ValueError("no frame with ground truth was segmented: the objective needs accuracies")
    return float(np.mean(accuracies))


def trial_outcome(scenarios, setting: Setting, seeds, cache_dir=None) -> tuple:
    """(score, None) of a trial, or (None, why) when its setting drives the loss to overflow: that trial fails, the
    search goes on."""
    try:
        return score(scenarios, setting, seeds, cache_dir), None
    except FloatingPointError as error:
        return None, str(error)


def training_scenarios(paths, worlds=None) -> list:
    """The training scenarios, on training worlds (the file's `worlds:` or `worlds`); any other range is refused."""
    scenarios = []
    for path in paths:
        scenario = load_scenario(path)
        chosen = worlds or scenario.worlds
        if chosen != "training":
            raise ValueError(f"{path}: tune-loss takes its worlds from the training range (worlds: training in "
                             f"the file, or --worlds training), got worlds {chosen!r}")
        scenarios.append(dataclasses.replace(scenario, worlds=chosen))
    return scenarios


def tune(paths, out, trials: int, workers: int = 2, choose=CHOOSE_SEEDS, held_out=SCORE_SEEDS, worlds=None,
         cache_dir=None, command: str = "", sampler_seed: int = 0, timeout: float | None = None,
         progress: bool = True, search=None, backend: str = "local", address: str | None = None, imports=()) -> dict:
    """Run (or resume) `search` (default LossSearch) to `trials` finished trials (or until `timeout` seconds
    have passed, when no new trial starts), `workers` at once on a local pool or on Ray (the cluster at `address`,
    else a local Ray of `workers` CPUs; `imports`, the resolved `--import` items, go to its workers: a local pool
    forks with them), score the best on the held-out seeds and write `out` — the loss file, or for a LearnerSearch
    the learner's chosen spec — with the search record; returns the record."""
    if backend not in ("local", "ray"):
        raise ValueError(f"backend must be 'local' or 'ray', got {backend!r}")
    if int(trials) < 1 or int(workers) < 1:
        raise ValueError(f"trials and workers must be ≥ 1, got trials={trials!r}, workers={workers!r}")
    choose, held_out = tuple(int(s) for s in choose), tuple(int(s) for s in held_out)
    if not choose or not held_out or set(choose) & set(held_out):
        raise ValueError(f"choosing seeds {list(choose)} and held-out seeds {list(held_out)} must be non-empty "
                         f"and disjoint")
    scenarios = training_scenarios(paths, worlds)
    for scenario in scenarios:  # a bad run seed is an error now, not in a worker
        for seed in (*choose, *held_out):
            scenario.world_seeds(seed)
    search = search or LossSearch()
    study = _study(Path(out), scenarios, choose, sampler_seed, search)
    trials_of = _RayTrials if backend == "ray" else _PoolTrials
    with trials_of(scenarios, int(workers), cache_dir, address, tuple(imports)) as evaluate:
        _search(study, evaluate, search, choose, int(trials), int(workers), timeout, progress)
        tuned = search.setting(study.best_trial.params)
        settings = {"tuned": tuned, search.start: search.setting(search.first()),
                    "frozen": Setting(tuned.weights, "frozen")}
        with tqdm(total=len(settings), desc=f"{search.label}: held out", unit="score", disable=not progress) as bar:
            scores = evaluate.scores(settings, held_out, bar)
    record = _record(study, search, scenarios, choose, held_out, scores, tuned, command, sampler_seed)
    if isinstance(search, LearnerSearch):
        write_text_atomic(Path(out), yaml.safe_dump({"learner": tuned.learner, "loss": search.loss.record(),
                                                     "provenance": record}, sort_keys=False, allow_unicode=True,
                                                    default_flow_style=None, width=110))
    else:
        write_loss_file(out, tuned.weights, record)
    return record


def _study(out: Path, scenarios, choose, sampler_seed: int, search):
    """The study in `<out>.journal`, created or resumed; a journal of another search is an error."""
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    journal = out.with_name(out.name + ".journal")
    journal.parent.mkdir(parents=True, exist_ok=True)
    storage = JournalStorage(JournalFileBackend(str(journal)))
    sampler = optuna.samplers.TPESampler(seed=sampler_seed, multivariate=True, constant_liar=True)
    study = optuna.create_study(study_name=STUDY, storage=storage, sampler=sampler, direction="maximize",
                                load_if_exists=True)
    attributes = {"scenarios": [s.name for s in scenarios], "worlds": [s.worlds for s in scenarios],
              "choose": list(choose), **search.attributes}
    if "search" not in study.user_attrs:
        study.set_user_attr("search", attributes)
        study.enqueue_trial(search.first())
    elif study.user_attrs["search"] != attributes:
        raise ValueError(f"{journal}: holds a search over {study.user_attrs['search']}, not {attributes}; "
                         f"give another --out or remove the journal")
    for trial in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        study.tell(trial.number, state=optuna.trial.TrialState.FAIL)  # left running by an interrupted search
    return study


def _search(study, evaluate, search, choose, trials, workers, timeout, progress):
    """Ask, evaluate (up to `workers` trials at once) and tell, until `trials` trials are complete or `timeout`
    seconds have passed (trials already started are finished)."""
    from optuna.trial import TrialState

    done = len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))
    with tqdm(total=trials, initial=min(done, trials), desc=search.label, unit="trial", disable=not progress) as bar:
        evaluate.search(_Trials(study, search, trials, workers, timeout, done, bar), choose, bar)


class _Trials:
    """A search's ask and tell: at most `workers` trials out, none asked once `trials` are complete or out, or
    after the deadline; `done` trials complete so far, the best value shown on `bar`."""

    def __init__(self, study, search, trials, workers, timeout, done, bar):
        self.study, self.search, self.trials, self.workers, self.bar = study, search, trials, workers, bar
        self.deadline = time.monotonic() + timeout if timeout is not None else float("inf")
        self.done, self.out = done, 0

    def ask(self):
        """(trial, setting) of the next trial, or None when no trial may start now."""
        if self.out >= self.workers or self.done + self.out >= self.trials or time.monotonic() >= self.deadline:
            return None
        trial = self.study.ask()
        self.out += 1
        return trial, self.search.setting(self.search.suggest(trial))

    def tell(self, trial, outcome) -> bool:
        """Tell the study a trial's outcome (`trial_outcome`); whether it completed (a failed one is said, and the
        search goes on)."""
        from optuna.trial import TrialState

        self.out -= 1
        value, failure = outcome
        if failure is not None:
            tqdm.write(f"trial {trial.number} failed: {failure}")
            self.study.tell(trial, state=TrialState.FAIL)
            return False
        self.study.tell(trial, value)
        self.done += 1
        self.bar.set_postfix(best=f"{self.study.best_value:.4f}")
        return True


class _PoolTrials:
    """Trials and scores on a local pool of `workers` one-thread processes."""

    def __init__(self, scenarios, workers: int, cache_dir=None, address=None, imports=()):
        self.scenarios, self.workers, self.cache_dir = scenarios, workers, cache_dir

    def __enter__(self):
        self.pool = ProcessPoolExecutor(max_workers=self.workers, initializer=_one_thread)
        return self

    def __exit__(self, *exc):
        self.pool.shutdown(cancel_futures=True)

    def search(self, state: _Trials, seeds, bar):
        pending = {}
        while True:
            for trial, setting in iter(state.ask, None):
                pending[self.pool.submit(trial_outcome, self.scenarios, setting, seeds, self.cache_dir)] = trial
            if not pending:
                return
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in finished:
                if state.tell(pending.pop(future), future.result()):
                    bar.update()

    def scores(self, settings: dict, seeds, bar) -> dict:
        futures = {name: self.pool.submit(score, self.scenarios, setting, seeds, self.cache_dir)
                   for name, setting in settings.items()}
        scores = {}
        for name, future in futures.items():
            scores[name] = future.result()
            bar.update()
        return scores


class _RayTrials:
    """Trials and scores as Ray jobs (cqp_env.runs.ray_backend): the study stays on the driver, a trial's frames go
    through the object store and its score comes back as a value; the next trial is asked when one lands."""

    def __init__(self, scenarios, workers: int, cache_dir=None, address=None, imports=()):
        self.scenarios, self.cache = scenarios, Path(cache_dir).expanduser() if cache_dir else default_cache_dir()
        self.imports = imports
        self.connection = ray_backend.connected(address, workers)
        self.frame_sets = {}  # run seeds -> the frame sets their worlds read, of every scenario

    def __enter__(self):
        self.connection.__enter__()
        return self

    def __exit__(self, *exc):
        return self.connection.__exit__(*exc)

    def _job(self, label: str, work, setting: Setting, seeds, land):
        seeds = tuple(seeds)
        if seeds not in self.frame_sets:
            self.frame_sets[seeds] = search_frame_sets(self.scenarios, seeds)
        sets = self.frame_sets[seeds]
        return ray_backend.Job(label, sets, self.cache, RemoteTrial(work, tuple(self.scenarios), setting, seeds, sets),
                               land, self.imports)

    def search(self, state: _Trials, seeds, bar):
        def job(asked):
            trial, setting = asked
            return self._job(f"trial {trial.number} of {state.search.label}", trial_outcome, setting, seeds,
                             functools.partial(land, trial))

        def land(trial, outcome):
            if not state.tell(trial, outcome):  # the bar counts it; the trial asked in its place is one more
                bar.total += 1
            return [job(asked) for asked in iter(state.ask, None)]

        first = [job(asked) for asked in iter(state.ask, None)]
        if first:
            ray_backend.run_jobs(first, bar=bar)

    def scores(self, settings: dict, seeds, bar) -> dict:
        scores = {}
        ray_backend.run_jobs([self._job(f"held-out score of {name}", score, s, seeds,
                                        functools.partial(scores.__setitem__, name)) for name, s in settings.items()],
                             bar=bar)
        return {name: scores[name] for name in settings}


def search_frame_sets(scenarios, seeds) -> list:
    """The frame sets a score over scenarios × run seeds reads, each once."""
    return list(dict.fromkeys(f for scenario in scenarios for k in seeds for f in world_frame_sets(scenario, k)))


@dataclass(frozen=True)
class RemoteTrial:
    """`work(scenarios, setting, seeds, node cache)` on a Ray worker, after checking that the node reads the frame
    sets the driver sent (a KITTI drive absent on that node would put its stand-in in its place)."""

    work: object
    scenarios: tuple
    setting: Setting
    seeds: tuple
    frame_sets: list  # the driver's

    def __call__(self, cache):
        here = search_frame_sets(self.scenarios, self.seeds)
        if here != self.frame_sets:
            raise RuntimeError(f"this node's frame sets {[f.label for f in here]} differ from the driver's "
                               f"{[f.label for f in self.frame_sets]} (a KITTI drive that differs between the nodes)")
        return self.work(list(self.scenarios), self.setting, self.seeds, cache)


def _record(study, search, scenarios, choose, held_out, scores, tuned: Setting, command, sampler_seed) -> dict:
    """The loss file's provenance: how the weights were found and how they scored."""
    import optuna
    from optuna.trial import TrialState

    def world_seeds(seeds):
        return {s.name: [list(s.world_seeds(k)) for k in seeds] for s in scenarios}

    trials = study.get_trials(deepcopy=False)
    start = next((t for t in trials if t.number == 0 and t.state == TrialState.COMPLETE), None)
    searched = (f"α and λ of six classes, reg, reg_share and {LEARNER}'s lr, delta, v; λ_l as in Table 4.1 "
                f"(inert under the CQP)") if isinstance(search, LossSearch) else (
                f"{search.learner}'s {', '.join(search.first())} under the loss {search.loss.name}")
    learner = LEARNER if isinstance(search, LossSearch) else search.learner
    return {
        "method": f"cqp-env tune-loss: Optuna {optuna.__version__} TPE (multivariate, constant liar, seed "
                  f"{sampler_seed}) over {searched}",
        "objective": f"mean prequential accuracy over all frames {learner} reaches, over scenarios × run seeds",
        "command": command,
        "written": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "scenarios": [os.path.relpath(s.path) if s.path else s.name for s in scenarios],
        "choose": {"run_seeds": list(choose), "world_seeds": world_seeds(choose)},
        "held_out": {"run_seeds": list(held_out), "world_seeds": world_seeds(held_out)},
        "trials": {"complete": sum(t.state == TrialState.COMPLETE for t in trials),
                   "failed": sum(t.state == TrialState.FAIL for t in trials)},
        "best_trial": study.best_trial.number,
        "best_value": float(study.best_value),
        f"{search.start}_value": float(start.value) if start else None,
        "held_out_score": {name: float(value) for name, value in scores.items()},
        "learner": tuned.learner,
        "space": {name: _space(distribution) for name, distribution in study.best_trial.distributions.items()},
    }


def _space(distribution) -> list:
    """A parameter's range [low, high] (with "log" when searched on a log scale), or its choices."""
    if hasattr(distribution, "choices"):
        return list(distribution.choices)
    return [distribution.low, distribution.high] + (["log"] if distribution.log else [])


def _one_thread():
    """Pool worker set-up: one thread for torch and BLAS (the pool is the parallelism)."""
    import torch

    torch.set_num_threads(1)
    threadpool_limits(limits=1)  # stays in force: the limiter is never restored in this process
