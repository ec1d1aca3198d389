"""Every Table 3.2 method on the frames of one world at one pairwise weight, scored and cached per world.

Θ is unit on the unaries and `weight` on every pairwise entry, so `weight` = 1 is the thesis's unit Θ and
1/`weight` the unary-to-pairwise ratio. The pairwise term is the contrast-sensitive one of Eq. 3.5 (Chapter 3).
Besides the seven methods of the table, `map` is α-expansion on CQP's own energy: the laser segments as robust
Pⁿ potentials with a prohibitive weight, i.e. hard constraints, the move-making approximation of the MAP that
CQP's relaxation also seeks. A world's results go to one JSON file per weight, written atomically after each
method, so an interrupted run resumes with the methods still missing.
"""
from __future__ import annotations

import json
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cqp_env.core.classes import N_CLASSES
from cqp_env.core.metrics import frame_confusion
from cqp_env.core.storage import write_text_atomic
from cqp_env.crf import objective, solve
from cqp_env.reproduce.chapter3.worlds import world_frames

PAIRWISE = "contrast"
HARD = 1e6  # robust-Pⁿ weight per segment member that makes splitting a segment prohibitive
# name -> (cqp_env.crf.solve method, options)
METHODS = {
    "unary": ("unary", {}),
    "icm": ("icm", {}),
    "mcmc": ("mcmc", {}),
    "lbp": ("lbp", {}),
    "qp": ("qp", {}),
    "hop": ("hop", {}),
    "cqp": ("cqp", {}),
    "map": ("hop", {"gamma_max": HARD}),
}
TABLE_METHODS = ("unary", "icm", "mcmc", "lbp", "qp", "hop", "cqp")


def theta_for(weight: float) -> np.ndarray:
    """Θ with unit unary weights and every pairwise weight (on and off the diagonal) equal to `weight`."""
    if not (np.isfinite(weight) and weight > 0):
        raise ValueError(f"pairwise weight must be a finite number > 0, got {weight!r}")
    return np.concatenate([np.ones(N_CLASSES), np.full(2 * N_CLASSES, float(weight))])


def frame_record(problem, pixels, method: str, weight: float) -> dict:
    """One method on one frame: its confusion matrix, objectives of Eq. 4.4a (constrained: None when it splits a
    laser segment), iterations and wall time."""
    name, options = METHODS[method]
    theta = theta_for(weight)
    start = time.perf_counter()
    solution = solve(problem, theta, name, pairwise=PAIRWISE, **options)
    seconds = time.perf_counter() - start
    constrained = objective(problem, theta, solution.labels, constrained=True, pairwise=PAIRWISE)
    confusion = frame_confusion(problem, solution.labels, pixels)
    return {"confusion": None if confusion is None else confusion.tolist(),
            "objective": float(solution.objective),
            "objective_constrained": float(constrained) if np.isfinite(constrained) else None,
            "iterations": int(solution.iterations), "seconds": seconds}


def pooled_confusion(records) -> np.ndarray:
    """The sum of a world's frame confusion matrices (frames without ground truth add nothing)."""
    total = np.zeros((N_CLASSES, N_CLASSES))
    for record in records:
        if record["confusion"] is not None:
            total += np.asarray(record["confusion"])
    return total


class WorldResults:
    """The cached per-frame records of the methods run on one world at one weight (`path`, JSON)."""

    def __init__(self, path, settings: dict):
        self.path, self.settings = Path(path), settings
        self.methods = {}
        if self.path.is_file():
            try:
                saved = json.loads(self.path.read_text())
            except ValueError as error:
                raise ValueError(f"{self.path}: not a results file ({error}); delete it to recompute") from None
            if saved.get("settings") == settings:
                self.methods = saved["methods"]

    def missing(self, methods) -> list:
        """The methods of `methods` not in the file, or saved with other solver settings."""
        return [m for m in methods if self.methods.get(m, {}).get("solver") != list(METHODS[m])]

    def add(self, method: str, records: list, cache_key: str):
        """Keep a method's frame records and rewrite the file atomically."""
        self.methods[method] = {"solver": list(METHODS[method]), "frames": records}
        write_text_atomic(self.path, json.dumps({"settings": self.settings, "prepared": cache_key,
                                                 "methods": self.methods}, indent=1))


def run_world(world, weight: float, methods, store, length: int, every: int, cache_dir) -> dict:
    """{method: frame records} of `methods` on the world's scored frames at `weight`, computing what is missing."""
    settings = {"drive": world.drive, "world_seed": world.seed, "weight": float(weight), "length": int(length),
                "every": int(every), "pairwise": PAIRWISE}
    results = WorldResults(Path(store) / world.name / f"weight_{float(weight):g}.json", settings)
    missing = results.missing(methods)
    if missing:
        frames = world_frames(world, length, every, cache_dir)
        for method in missing:
            records = [dict(position=position, **frame_record(problem, pixels, method, weight))
                       for position, problem, pixels in frames.frames]
            results.add(method, records, frames.cache_key)
    return {m: results.methods[m]["frames"] for m in methods}


@dataclass(frozen=True)
class Unit:
    """One piece of work: `methods` on the frames 0, every, … of the first `length` of a world, at `weight`."""

    world: object
    weight: float
    methods: tuple
    length: int
    every: int


def _run_unit(unit: Unit, store, cache_dir) -> dict:
    return run_world(unit.world, unit.weight, unit.methods, store, unit.length, unit.every, cache_dir)


def run_units(units, store, cache_dir, workers: int = 1, bar=None) -> dict:
    """{(world, weight): {method: records}} of every unit, `workers` processes at a time (frames must be prepared)."""
    results = {}

    def keep(unit, value):
        results.setdefault((unit.world, unit.weight), {}).update(value)
        if bar is not None:
            bar.update()

    if workers <= 1 or len(units) <= 1:
        for unit in units:
            keep(unit, _run_unit(unit, store, cache_dir))
        return results
    # spawned, not forked: the parent has torch's thread pools, which a forked child can deadlock on
    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(_run_unit, unit, store, cache_dir): unit for unit in units}
        for future in as_completed(futures):
            keep(futures[future], future.result())
    return results
