"""Jobs (runs, oracle fits) on a Ray cluster whose nodes share no folder with the driver (docs/ray.md).

Every input travels as an argument or an object and every result comes back as a value: a world's frames are
prepared by a remote task that returns the files, which the driver writes into its frames cache and puts into the
object store once per frame set (the primary copy on the driver's node, so a lost worker node loses nothing the
jobs need); a job's worker writes the frames it reads into its node cache, computes, and returns its result, which
the driver lands (writes into --out). Jobs go out a world at a time, at most two per cluster CPU ahead, a frame set
put when its first job goes and dropped when the last job reading it has landed, so the store holds the frames of
the worlds being run, not of the whole sweep. A job's `land` may return further jobs, sent as they come (a search
asks its next trial when one lands).

Faults: a task on a node that dies is retried elsewhere (`RETRIES`: max_retries=3 for system failures,
retry_exceptions=False), and since only the driver writes, once, as each result arrives, every result lands
exactly once. A task that raises stops the work, naming its job; so does Ctrl-C, and either way the remote tasks
still going are cancelled (force). Every task carries the driver's code digest (cqp_env.runs.code_digest) and
checks it on its node, and the user policies (`--import`) go with it as source (cqp_env.runs.shipped_policies).
"""
from __future__ import annotations

import contextlib
import socket
from dataclasses import dataclass
from pathlib import Path

from cqp_env.runs import frame_sets, shipped_policies
from cqp_env.runs.code_digest import check_code_digest, code_digest
from cqp_env.runs.one_thread import one_thread
# ray is imported inside the functions that use it: it takes seconds to load and `cqp-env --help` must not pay for it

RETRIES = {"max_retries": 3, "retry_exceptions": False}  # retried when a node or worker dies, never when a job raises
PREPARE_MEMORY = 1 << 30  # bytes a remote preparation declares (rendering and perception of a full-size frame)


@dataclass
class Job:
    """One remote task: what it computes on a worker (`work(node cache)`, picklable) from the frame sets it reads
    and what the driver does with its result (`land(result)`, which may return further jobs); `label` names it in
    errors."""

    label: str
    frame_sets: list      # the FrameSets its work reads (cqp_env.runs.frame_sets: world_frame_sets, segment_frame_sets)
    cache: Path           # the driver's frames cache of those frame sets
    work: object
    land: object
    imports: tuple = ()   # resolved `--import` items the worker imports first


class JobFailed(RuntimeError):
    """A remote job raised, or its node failed more often than the retries allow."""


def run_jobs(jobs, workers: int = 2, address: str | None = None, bar=None) -> dict:
    """Run every job on Ray (the cluster at `address`, else a local Ray of `workers` CPUs), landing each result as it
    arrives; `bar` (a tqdm) counts the preparations and jobs. Returns {"object_store_peak": bytes of frame sets held
    in the object store at once, "prepared": frame sets prepared remotely}."""
    with connected(address, workers):
        return _Schedule(jobs, bar).run()


@contextlib.contextmanager
def connected(address: str | None = None, workers: int = 2):
    """Ray for the block: the cluster at `address`, else a local Ray of `workers` CPUs, unless Ray is already
    initialised (then left as it is), so that a command running several batches of jobs starts Ray once."""
    import ray

    if ray.is_initialized():
        yield
        return
    if address:
        ray.init(address=address, log_to_driver=False)
    else:
        ray.init(num_cpus=int(workers), include_dashboard=False, log_to_driver=False)
    try:
        yield
    finally:
        ray.shutdown()


class _Schedule:
    """The driver's side: frame sets prepared or read, put, shared by the jobs that read them, dropped after them."""

    def __init__(self, jobs, bar):
        import ray

        self.ray, self.bar, self.digest = ray, bar, code_digest()
        self.needs = {}  # id(job) -> the (cache, frame set) keys it reads
        self.readers = {}  # (cache, frame set) -> jobs not yet landed that read it
        self.objects, self.sizes = {}, {}  # (cache, frame set) -> its object in the store, its bytes
        self.pending = {}  # ObjectRef -> ("prepare", key) | ("job", job)
        self.held = self.peak = self.prepared = 0
        self.known, self.on_driver = set(), set()  # frame sets seen; those whose files are in the driver's cache
        self.waiting = []
        self.limit = max(2, 2 * int(ray.cluster_resources().get("CPU", 1)))  # jobs sent ahead of free CPUs
        self.remote_job = ray.remote(num_cpus=1, **RETRIES)(_remote_job)
        self.remote_prepare = ray.remote(num_cpus=1, memory=PREPARE_MEMORY, **RETRIES)(_remote_prepare)
        self.policies = {}  # an `--import` item -> its shipped form (cqp_env.runs.shipped_policies), read once
        self.jobs = list(jobs)

    def _add(self, jobs):
        """Queue jobs (the jobs of one world side by side, so that its frame sets are held while they run only) and
        prepare on the cluster the frame sets they read that the driver's cache does not hold."""
        first = {}
        for job in sorted(jobs, key=lambda job: first.setdefault(tuple(job.frame_sets), len(first))):
            self.needs[id(job)] = [(Path(job.cache), s) for s in job.frame_sets]
            for item in job.imports:
                if item not in self.policies:
                    self.policies[item] = shipped_policies.ship([item])[0]
            for key in self.needs[id(job)]:
                self.readers[key] = self.readers.get(key, 0) + 1
                if key in self.known:
                    continue
                self.known.add(key)
                if frame_sets.cached_files(key[1], key[0]) is None:
                    self.pending[self.remote_prepare.remote(key[1], self.digest)] = ("prepare", key)
                    self._grow(1)
                else:
                    self.on_driver.add(key)
            self.waiting.append(job)

    def run(self) -> dict:
        ray = self.ray
        try:
            self._add(self.jobs)
            self._submit()
            while self.pending:
                ready, _ = ray.wait(list(self.pending), num_returns=1)
                kind, item = self.pending.pop(ready[0])
                value = self._value(ready[0], item[1].label if kind == "prepare" else item.label)
                if kind == "prepare":
                    frame_sets.land_files(item[0], value)
                    self.prepared += 1
                    self.on_driver.add(item)
                else:
                    self._add(item.land(value) or ())
                    self._release(item)
                self._submit()
                if self.bar is not None:
                    self.bar.update()
        except BaseException:  # Ctrl-C, SIGTERM or a failed job: stop the remote tasks still going
            for ref in self.pending:
                ray.cancel(ref, force=True)
            raise
        return {"object_store_peak": self.peak, "prepared": self.prepared}

    def _value(self, ref, label):
        """The result of a finished task; a task that raised or whose retries ran out is a JobFailed naming its job."""
        try:
            return self.ray.get(ref)
        except self.ray.exceptions.RayTaskError as error:
            cause = getattr(error, "cause", None) or error
            raise JobFailed(f"{label}: {type(cause).__name__}: {cause}") from error
        except self.ray.exceptions.RayError as error:
            raise JobFailed(f"{label}: failed on the Ray cluster after {RETRIES['max_retries']} retries: {error}") \
                from error

    def _put(self, key, paths):
        """Put a frame set's run payload into the object store, once, from the driver (its primary copy here)."""
        payload = frame_sets.run_payload(key[1], paths)
        self.objects[key] = self.ray.put(payload)
        self.sizes[key] = sum(len(data) for data in payload.values())
        self.held += self.sizes[key]
        self.peak = max(self.peak, self.held)

    def _submit(self):
        """Send waiting jobs, in order, whose frame sets are all in the driver's cache, while fewer than `limit` jobs
        are out; a frame set is put into the object store when its first job is sent."""
        out = sum(kind == "job" for kind, _ in self.pending.values())
        still = []
        for job in self.waiting:
            keys = self.needs[id(job)]
            if out >= self.limit or not all(key in self.objects or key in self.on_driver for key in keys):
                still.append(job)
                continue
            for key in keys:
                if key not in self.objects:
                    self._put(key, frame_sets.cached_files(key[1], key[0]))
            refs = [self.objects[key] for key in keys]
            policies = tuple(self.policies[item] for item in job.imports)
            self.pending[self.remote_job.remote(job.work, self.digest, policies, *refs)] = ("job", job)
            out += 1
        self.waiting = still

    def _release(self, job):
        """Drop the frame sets no job still to land reads (Ray frees an object when no reference is left)."""
        for key in self.needs[id(job)]:
            self.readers[key] -= 1
            if self.readers[key] == 0:
                del self.objects[key]
                self.held -= self.sizes.pop(key)

    def _grow(self, n: int):
        if self.bar is not None:
            self.bar.total += n
            self.bar.refresh()


def _where() -> str:
    return f"Ray node {socket.gethostname()}"


def _remote_prepare(frame_set, digest: str) -> dict:
    """Worker: prepare a frame set into the node cache; returns its files {name: bytes}."""
    check_code_digest(digest, _where())
    with one_thread():
        return frame_sets.prepare_here(frame_set, frame_sets.node_cache())


def _remote_job(work, digest: str, policies, *payloads):
    """Worker: the job's frames into the node cache, its policies imported, then `work(node cache)` on one thread."""
    check_code_digest(digest, _where())
    cache = frame_sets.node_cache()
    for payload in payloads:
        frame_sets.materialize(cache, payload)
    shipped_policies.install(policies, cache)
    with one_thread():
        return work(cache)
