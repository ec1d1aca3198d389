"""Oracle files (cqp_env.oracle) of many scenarios and run seeds, fitted in this process, or as jobs, one per world
and segment, on a local process pool or on Ray, whose fits come back as values and are written by the driver, a file
when its last segment has landed (cqp_env.runs.local_backend, cqp_env.runs.ray_backend). The file is what resumes, on
every backend: a file whose segments did not all land is fitted again whole."""
from __future__ import annotations

import functools
import json
from dataclasses import dataclass, field
from pathlib import Path

from tqdm.auto import tqdm

from cqp_env.core.storage import write_text_atomic
from cqp_env.online.env import SegmentationStream
from cqp_env.oracle import OracleBudget, current_oracle_file, oracle_key, scenario_oracles
from cqp_env.runs.frame_sets import segment_frame_sets
from cqp_env.runs.local_backend import run_jobs_local
from cqp_env.runs.ray_backend import Job, run_jobs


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

    @property
    def segments(self) -> int:
        return len(self.scenario.segments)

    def fit(self, cache=None, only=None) -> dict:
        """The oracle file's content, fitted here from the frames cache `cache` (default its own); `only` (segment
        indices) fits those segments alone."""
        return scenario_oracles(self.scenario, self.seed, self.env_options, cache_dir=cache or self.cache,
                                budget=self.budget, progress=False, only=only)

    def write(self, result: dict) -> None:
        write_text_atomic(self.path, json.dumps(result, indent=1, allow_nan=True))


@dataclass(frozen=True)
class RemoteOracle:
    """One segment of an oracle file fitted in a worker from a frames cache (its node's on Ray), after checking it
    fits what the driver asked for."""

    oracle: OracleFile
    key: str  # the driver's oracle key
    segment: int

    def __call__(self, cache) -> dict:
        here = self.oracle.key(cache)
        if here != self.key:
            raise RuntimeError(f"{self.oracle.path}: this node's oracle key {here} differs from the driver's "
                               f"{self.key} (a KITTI drive or model that differs between the nodes)")
        return self.oracle.fit(cache, only=[self.segment])


class _Gathered:
    """The driver's side of an oracle file fitted a segment a job: written, whole, when its last segment lands."""

    def __init__(self, oracle: OracleFile):
        self.oracle, self.parts = oracle, {}

    def land(self, k: int, part: dict) -> None:
        self.parts[k] = part
        if len(self.parts) == self.oracle.segments:
            self.oracle.write({**part, "segments": [s for j in sorted(self.parts) for s in self.parts[j]["segments"]]})


def oracle_jobs(oracles) -> list:
    """One job per oracle file and segment, reading that segment's frame sets only."""
    jobs = []
    for oracle in oracles:
        key, gathered = oracle.key(oracle.cache), _Gathered(oracle)
        for k, segment in enumerate(oracle.scenario.segments):
            jobs.append(Job(f"oracle {oracle.path} segment {segment.name}",
                            segment_frame_sets(oracle.scenario, oracle.seed, k), oracle.cache,
                            RemoteOracle(oracle, key, k), functools.partial(gathered.land, k)))
    return jobs


def fit_oracle_files(oracles, backend: str = "local", workers: int = 2, address: str | None = None,
                     progress: bool = True) -> None:
    """Fit and write every oracle file given (callers leave out the `current` ones): one at a time in this process
    (workers=1), or as jobs, one per world and segment, on a pool of `workers` processes or on Ray. The bar counts
    segments and the frame sets prepared."""
    oracles = list(oracles)
    total = sum(o.segments for o in oracles)
    with tqdm(total=total, desc="oracles", unit="segment", disable=not progress or not oracles) as bar:
        if not oracles:
            return
        if backend == "ray":
            run_jobs(oracle_jobs(oracles), workers, address, bar)
        elif int(workers) <= 1:
            for oracle in oracles:
                oracle.write(oracle.fit())
                bar.update(oracle.segments)
        else:
            run_jobs_local(oracle_jobs(oracles), int(workers), bar)
