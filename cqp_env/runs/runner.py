"""Running learners on scenarios: one run = (scenario, learner, seed) -> a per-frame CSV and a JSON summary.

A run is finished exactly when its JSON summary exists; both files are written atomically (temp file +
os.replace, CSV first), so an interrupted run or sweep loses nothing finished and never leaves a half
file behind. Sweeps run the cross product of scenarios × learners × seeds on a local process pool or on
Ray, skipping finished runs.

>>> from cqp_env.runs.runner import run_one
>>> summary = run_one("scenarios/problems_switch_small.yaml", "adagrad", seed=0, out_dir="results")  # doctest: +SKIP
"""
from __future__ import annotations

import csv
import functools
import io
import json
import os
import re
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

import learners
from cqp_env.core.classes import N_THETA
from cqp_env.online.env import SegmentationStream
from cqp_env.online.run_key import run_key
from cqp_env.scenarios import load_scenario
from cqp_env.core.storage import keyed_result, write_text_atomic
from cqp_env.online.scenario_frames import ScenarioFrames, results_cache_dir
from cqp_env.runs.one_thread import one_thread
from cqp_env.runs.frame_sets import world_frame_sets
from cqp_env.runs.local_backend import run_jobs_local
from cqp_env.runs.ray_backend import Job, run_jobs

FRAME_COLUMNS = ("frame", "segment", "switch", "after_switch", "frames_since_switch", "loss", "segment_time",
                 "grad_time", "learner_resets")
THETA_COLUMNS = tuple(f"theta_{i}" for i in range(N_THETA))
TIMING_COLUMNS = ("segment_time", "grad_time")


@dataclass(frozen=True)
class RunTask:
    """One run of a sweep: where its results go and what produces them."""

    scenario: object       # the Scenario, or the path of its file (read when the run starts)
    learner: str           # learner spec NAME[:k=v,...]
    seed: int
    out_dir: str
    env_options: tuple = ()  # (key, value) overrides of the scenario's env options
    name: str = ""         # the scenario's name (read from its file when not given)
    imports: tuple = ()    # policy modules or files (`--import`) a worker imports before it builds the learner

    def __post_init__(self):
        if not self.name:
            object.__setattr__(self, "name", load_scenario(self.scenario).name)

    @property
    def stem(self) -> Path:
        """Results path without suffix: OUT/<scenario name>/<learner slug>[__<option>=<value>...]__seed<k>."""
        options = "".join(f"__{learner_slug(f'{k}={v}')}" for k, v in self.env_options)
        return Path(self.out_dir) / self.name / f"{learner_slug(self.learner)}{options}__seed{self.seed}"

    @property
    def summary_path(self) -> Path:
        stem = self.stem
        return stem.parent / f"{stem.name}.json"

    @property
    def frames_path(self) -> Path:
        stem = self.stem
        return stem.parent / f"{stem.name}.csv"


def learner_slug(spec: str) -> str:
    """A file-name-safe form of a learner spec ('adagrad:lr=0.05' -> 'adagrad_lr=0.05')."""
    return re.sub(r"[^A-Za-z0-9=.+-]+", "_", spec).strip("_")


def run_one(scenario, learner: str, seed: int, out_dir, env_options=None, cache_dir=None, progress=True,
            position=0) -> dict:
    """Run one learner over a scenario (a Scenario, or a file read now) with one seed; write (atomically) and
    return its summary.

    A finished run whose key matches (`run_key`: nothing that changes its result has changed) is not redone:
    its summary is read back. A stale or unreadable result is set aside (see `finished_summary`) and redone.
    """
    scenario = load_scenario(scenario)
    task = RunTask(scenario, learner, int(seed), str(out_dir), tuple(sorted((env_options or {}).items())), scenario.name)
    env, agent, key = _run_setup(scenario, task, cache_dir)
    finished = finished_summary(task, key["digest"])
    if finished is not None:
        return finished
    summary, rows = compute_run(scenario, task, env, agent, key, progress, position)
    write_run(task, summary, csv_text(rows))
    return summary


def compute_run(scenario, task: RunTask, env, agent, key, progress=False, position=0):
    """(summary, per-frame rows) of one run, computed here and written nowhere (`_run_setup` gives env, agent, key)."""
    seed = task.seed
    started = time.perf_counter()
    rows, steps = run_episode(env, agent, seed, progress, position, f"{scenario.name} {task.learner} s{seed}")
    elapsed = time.perf_counter() - started
    summary = summarise(rows, scenario.switch_frames(), scenario.recovery_frames)
    summary.update({
        "scenario": scenario.name, "scenario_path": str(scenario.path) if scenario.path else None,
        "learner": task.learner, "seed": seed, "env_overrides": dict(task.env_options), "frames": len(rows),
        "steps": steps, "seconds": elapsed, "steps_per_second": steps / elapsed if elapsed else float("nan"),
        "env_options": _jsonable(vars(env.options)), "switch_frames": scenario.switch_frames(),
        "recovery_frames": scenario.recovery_frames,
        "stand_ins": [{"segment": s, "kitti": k, "stand_in": t} for s, k, t in env.scenario_frames.substitutions],
        "world_seeds": [int(seed) for seed in env.scenario_frames.world_seeds],
        "final_theta": env.theta.tolist(),
        "loss": env.loss.record(),  # which loss ran: name, file, digest and weights (cqp_env.crf.loss_file)
        "key": key["digest"], "key_fields": key["fields"],
    })
    return summary, rows


def write_run(task: RunTask, summary: dict, frames_csv: str) -> None:
    """A run's result files, each atomically, the CSV first: the run is finished exactly when its JSON exists."""
    write_text_atomic(task.frames_path, frames_csv)
    write_text_atomic(task.summary_path, json.dumps(summary, indent=1, sort_keys=True, allow_nan=True))


def frames_cache(out_dir, given=None) -> Path:
    """The one default of every command's frames cache: `given` (--cache), else $CQP_ENV_CACHE, else
    OUT/.cache beside the results (prepared frames are keyed by content, so any of them can be shared)."""
    return Path(given or os.environ.get("CQP_ENV_CACHE") or results_cache_dir(out_dir)).expanduser()


def _run_setup(scenario, task: RunTask, cache_dir=None):
    """(env, learner, run key) of a task; `scenario` is its loaded Scenario."""
    env = SegmentationStream(scenario, cache_dir=frames_cache(task.out_dir, cache_dir), record_timing=True, **dict(task.env_options))
    agent = learners.make_from_spec(task.learner)
    return env, agent, run_key(env, agent, task.seed)


def finished_summary(task: RunTask, digest: str) -> dict | None:
    """The summary of a finished run with key `digest`, or None when the run must be (re)done.

    A summary that cannot be read is moved to <scenario>/corrupt/, one whose key differs (the scenario, an
    option, the loss, a model or the learner changed since) to <scenario>/superseded/<old key>/, each with a
    message naming the file; the run's CSV goes with it. Nothing is deleted.
    """
    return keyed_result(task.summary_path, digest, (task.frames_path,), then="the run is redone")


def is_finished(task: RunTask) -> bool:
    """Whether the task's result exists and is current (a stale or corrupt one is set aside); the key is only
    computed when there is a result to compare it with."""
    if not task.summary_path.exists():
        return False
    scenario = load_scenario(task.scenario)
    _, _, key = _run_setup(scenario, task)
    return finished_summary(task, key["digest"]) is not None


def run_episode(env, agent, seed, progress=False, position=0, label=""):
    """Run one learner through one episode of `env`; returns the per-segmented-frame result rows and the step count.

    The rows' timing columns are NaN unless the env was made with record_timing=True.
    """
    obs, info = env.reset(seed=int(seed))
    agent.reset(obs["theta"])
    rows, losses, grad_times = [], [], []
    rows.append(_row(info, env, agent, [], []))
    steps = 0
    with tqdm(total=env.n_steps, desc=label, unit="step", disable=not progress, position=position,
              leave=position == 0, dynamic_ncols=True) as bar:
        while True:
            losses.append(float(obs["loss"][0]))
            delta = agent.step(obs)
            obs, _, terminated, truncated, info = env.step(delta)
            grad_times.append(info.get("grad_time", float("nan")))
            steps += 1
            bar.update()
            if info.get("segmented"):
                rows.append(_row(info, env, agent, losses, grad_times))
                losses, grad_times = [], []
            if terminated or truncated:
                return rows, steps


def _row(info, env, agent, losses, grad_times) -> dict:
    row = {"frame": info["eval_frame"], "segment": info["eval_segment"], "switch": int(info["eval_switch"]),
           "after_switch": int(info["eval_after_switch"]), "frames_since_switch": info["frames_since_switch"],
           "loss": float(np.mean(losses)) if losses else float("nan"),
           "segment_time": info.get("segment_time", float("nan")),
           "grad_time": float(np.mean(grad_times)) if grad_times else float("nan"),
           "learner_resets": int(agent.state.get("resets", 0)) if isinstance(getattr(agent, "state", None), dict) else 0}
    row.update(info.get("metrics", {}))
    row.update(zip(THETA_COLUMNS, env.theta.tolist()))
    return row


def summarise(rows, switch_frames, recovery_frames) -> dict:
    """Mean of every metric over the scored frames, and post-switch recovery: mean accuracy over the
    `recovery_frames` frames from each switch on (docs/design.md "Metrics"; Figure 4.9)."""
    metric_keys = [k for k in rows[0].keys() | set().union(*rows)
                   if k not in FRAME_COLUMNS and k not in THETA_COLUMNS]
    summary = {}
    for key in sorted(metric_keys):
        values = np.array([r.get(key, np.nan) for r in rows], dtype=np.float64)
        summary[key] = float(np.nanmean(values)) if np.any(np.isfinite(values)) else float("nan")
    frames = np.array([r["frame"] for r in rows])
    accuracy = np.array([r.get("accuracy", np.nan) for r in rows], dtype=np.float64)
    per_switch = []
    for start in switch_frames:
        chosen = (frames >= start) & (frames < start + recovery_frames) & np.isfinite(accuracy)
        per_switch.append(float(accuracy[chosen].mean()) if chosen.any() else float("nan"))
    summary["recovery_per_switch"] = per_switch
    summary["recovery"] = float(np.nanmean(per_switch)) if np.any(np.isfinite(per_switch)) else float("nan")
    summary["learner_resets"] = int(rows[-1]["learner_resets"])
    return summary


# ---------------------------------------------------------------------------------- files
def write_csv_atomic(path, rows) -> Path:
    """Per-frame rows as CSV (`csv_text`), written atomically."""
    return write_text_atomic(path, csv_text(rows))


def csv_text(rows) -> str:
    """Per-frame rows as CSV text: fixed columns first, then metrics, then Θ."""
    extra = sorted({k for r in rows for k in r} - set(FRAME_COLUMNS) - set(THETA_COLUMNS))
    columns = list(FRAME_COLUMNS) + extra + list(THETA_COLUMNS)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, restval="nan", lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in row.items()})
    return buffer.getvalue()


def read_csv(path) -> dict:
    """A per-frame CSV as {column: numpy array} (strings kept for the segment column)."""
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    if not rows:
        raise ValueError(f"{path}: no rows")
    return {key: (np.array([r[key] for r in rows]) if key == "segment"
                  else np.array([float(r[key]) for r in rows])) for key in rows[0]}


def _jsonable(mapping: dict) -> dict:
    return {k: (dict(v) if isinstance(v, dict) else v) for k, v in mapping.items()}


# ---------------------------------------------------------------------------------- sweeps
def sweep_tasks(scenarios, learner_specs, seeds, out_dir, env_options=None, imports=()) -> list:
    """The cross product scenarios × learners × seeds (learners/seeds default to each scenario's own); each
    scenario a Scenario or a file read here, once, and carried by its tasks, with the policy modules (`imports`)
    a worker needs."""
    tasks = []
    options = tuple(sorted((env_options or {}).items()))
    for source in scenarios:
        scenario = load_scenario(source)
        for learner in learner_specs or scenario.learners:
            for seed in seeds if seeds is not None else scenario.seeds:
                tasks.append(RunTask(scenario, learner, int(seed), str(out_dir), options, scenario.name, tuple(imports)))
    return tasks


def prepare_scenarios(scenarios, out_dir, cache_dir=None):
    """Prepare the frame sources of every scenario once, before workers start (they then only read the cache)."""
    for path in scenarios:
        ScenarioFrames(load_scenario(path), cache_dir=frames_cache(out_dir, cache_dir)).prepare()


def _run_task(task: RunTask) -> str:
    """One run in this process, on one thread for torch, BLAS and OpenMP (cqp_env.runs.one_thread)."""
    learners.import_policies(task.imports)
    with one_thread():
        run_one(task.scenario, task.learner, task.seed, task.out_dir, dict(task.env_options), progress=False)
    return str(task.stem)


class RunKeyMismatch(RuntimeError):
    """A worker would compute another run than the driver asked for (another drive, policy or model on its node)."""


@dataclass(frozen=True)
class RemoteRun:
    """A run computed in a worker from a frames cache (its node's on Ray, the one cache on a local pool): checked
    against the driver's run key, then returned as (summary, CSV text) for the driver to write."""

    task: RunTask
    key: dict  # the driver's run key of the task

    def __call__(self, cache):
        scenario = load_scenario(self.task.scenario)
        env, agent, key = _run_setup(scenario, self.task, cache)
        if key["digest"] != self.key["digest"]:
            differ = sorted(k for k in key["fields"].keys() | self.key["fields"].keys()
                            if key["fields"].get(k) != self.key["fields"].get(k))
            raise RunKeyMismatch(f"{self.task.stem}: this node's run key {key['digest']} differs from the driver's "
                                 f"{self.key['digest']} in {', '.join(differ)} (a KITTI drive, policy or model that "
                                 "differs between the nodes)")
        summary, rows = compute_run(scenario, self.task, env, agent, key)
        return summary, csv_text(rows)


def sweep_jobs(todo) -> list:
    """The jobs of unfinished runs (cqp_env.runs.ray_backend.Job): each computed in a worker and written into OUT
    by the driver."""
    jobs = []
    for task in todo:
        scenario = load_scenario(task.scenario)
        key = _run_setup(scenario, task)[2]
        jobs.append(Job(f"run {task.stem}", world_frame_sets(scenario, task.seed), frames_cache(task.out_dir),
                        RemoteRun(task, key), functools.partial(_land_run, task), tuple(task.imports)))
    return jobs


def _land_run(task: RunTask, result) -> None:
    write_run(task, *result)


def sweep(tasks, backend: str = "local", workers: int = 2, address: str | None = None, progress=True,
          desc: str = "sweep") -> list:
    """Run every unfinished task; returns the result stems of all tasks. Finished runs are never redone. `desc`
    names the progress bar."""
    if backend not in ("local", "ray"):
        raise ValueError(f"backend must be 'local' or 'ray', got {backend!r}")
    if int(workers) < 1:
        raise ValueError(f"workers must be ≥ 1, got {workers!r}")
    todo = [t for t in tasks if not is_finished(t)]
    with tqdm(total=len(tasks), initial=len(tasks) - len(todo), desc=desc, unit="run", disable=not progress) as bar:
        if backend == "ray":
            _sweep_ray(todo, workers, address, bar)
        elif workers == 1:
            for task in todo:
                _run_task(task)
                bar.update()
        elif todo:
            run_jobs_local(sweep_jobs(todo), int(workers), bar)
    return [t.stem for t in tasks]


def _sweep_ray(todo, workers, address, bar):
    """The runs as Ray jobs (cqp_env.runs.ray_backend); the object store's peak is said at the end."""
    if not todo:
        return
    record = run_jobs(sweep_jobs(todo), workers, address, bar)
    message = (f"Ray: {len(todo)} runs, {record['prepared']} frame sets prepared on the cluster, object store peak "
               f"{record['object_store_peak'] / 1e6:.1f} MB of frames")
    if bar is not None and not bar.disable:
        bar.write(message)
