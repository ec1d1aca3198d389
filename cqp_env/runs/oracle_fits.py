"""Oracle files (cqp_env.oracle) of many scenarios and run seeds, fitted in this process, on a local process pool, or
as Ray jobs whose oracle comes back as a value and is written by the driver (cqp_env.runs.ray_backend)."""
from __future__ import annotations

import json
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

from tqdm.auto import tqdm

from cqp_env.core.storage import write_text_atomic
from cqp_env.online.env import SegmentationStream
from cqp_env.oracle import OracleBudget, current_oracle_file, oracle_key, scenario_oracles
from cqp_env.runs.one_thread import one_thread
from cqp_env.runs.ray_backend import Job, run_jobs
from cqp_env.runs.runner import prepare_worlds


@dataclass(frozen=True)
class OracleFile:
    """The oracle file `path` of one scenario and run seed under env options, its frames in the cache `cache`."""

    path: Path
    scenario: object
    seed: int
    cache: Path
    budget: OracleBudget = OracleBudget()
    env_options: dict = field(default_factory=dict)

    def current(self) -> bool:
        """Whether the file holds this oracle (a stale or unreadable one is set aside)."""
        return current_oracle_file(self.path, self.scenario, self.seed, self.env_options, self.cache, self.budget)

    def key(self, cache) -> str:
        return oracle_key(SegmentationStream(self.scenario, cache_dir=cache, **self.env_options), self.budget, self.seed)

    def fit(self, cache=None) -> dict:
        """The oracle file's content, fitted here from the frames cache `cache` (default its own)."""
        return scenario_oracles(self.scenario, self.seed, self.env_options, cache_dir=cache or self.cache,
                                budget=self.budget, progress=False)

    def write(self, result: dict) -> None:
        write_text_atomic(self.path, json.dumps(result, indent=1, allow_nan=True))


@dataclass(frozen=True)
class RemoteOracle:
    """An oracle fitted on a Ray worker from its node cache, after checking it fits what the driver asked for."""

    oracle: OracleFile
    key: str  # the driver's oracle key

    def __call__(self, cache) -> dict:
        here = self.oracle.key(cache)
        if here != self.key:
            raise RuntimeError(f"{self.oracle.path}: this node's oracle key {here} differs from the driver's "
                               f"{self.key} (a KITTI drive or model that differs between the nodes)")
        return self.oracle.fit(cache)


def fit_oracle_files(oracles, backend: str = "local", workers: int = 2, address: str | None = None,
                     progress: bool = True) -> None:
    """Fit and write every oracle file given (callers leave out the `current` ones): one at a time in this process
    (workers=1), on a pool of `workers` processes after preparing their worlds here, or as Ray jobs."""
    oracles = list(oracles)
    with tqdm(total=len(oracles), desc="oracles", unit="fit", disable=not progress or not oracles) as bar:
        if backend == "ray":
            jobs = [Job(f"oracle {o.path}", o.scenario, o.seed, o.cache, RemoteOracle(o, o.key(o.cache)),
                        o.write) for o in oracles]
            if jobs:
                run_jobs(jobs, workers, address, bar)
        elif min(int(workers), len(oracles)) <= 1:
            for oracle in oracles:
                oracle.write(oracle.fit())
                bar.update()
        else:
            prepare_worlds((o.scenario, o.seed, o.cache) for o in oracles)  # a pool worker may not start its own pool
            context = multiprocessing.get_context("forkserver")
            with ProcessPoolExecutor(min(int(workers), len(oracles)), mp_context=context) as pool:
                for _ in pool.map(_fit_in_worker, oracles):
                    bar.update()


def _fit_in_worker(oracle: OracleFile) -> str:
    """Pool worker: one oracle file, on one thread."""
    with one_thread():
        oracle.write(oracle.fit())
    return str(oracle.path)
