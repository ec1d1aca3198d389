"""Jobs (runs, oracle fits) on a process pool of this machine, laid out as on Ray (cqp_env.runs.ray_backend): every
frame set the jobs read that the frames cache lacks is prepared by a pool task of its own, side by side with the
others and with the jobs whose frames are there, straight into the one frames cache; a job is queued once its frame
sets are all there, computes in a worker and returns its result, which the driver lands (writes into --out).

Preparing a sweep's worlds one after another in the driver, each with a small pool of its own, left a core idle
between frame sets and every run waiting for the last world (docs/results/command_timings.md). Ctrl-C, SIGTERM or a
job that raises stops the pool at once; what landed stays, and the next call resumes from it.
"""
from __future__ import annotations

import multiprocessing
import os
import queue

import learners
from cqp_env.core.workers import ignore_interrupts
from cqp_env.runs import frame_sets
from cqp_env.runs.one_thread import one_thread
from cqp_env.runs.ray_backend import JobFailed

# what the forkserver imports once, so that each worker starts without importing torch and the env again
PRELOAD = ["torch", "cqp_env.online.env", "cqp_env.runs.runner", "learners"]


def run_jobs_local(jobs, workers: int = 2, bar=None) -> dict:
    """Run every job (cqp_env.runs.ray_backend.Job) on a pool of `workers` processes, landing each result as it
    arrives; `bar` (a tqdm) counts the preparations and jobs. Returns {"prepared": frame sets prepared}."""
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(PRELOAD)
    # the resource tracker (started with the pool) would warn of the semaphores of a terminated pool, which it frees
    os.environ.setdefault("PYTHONWARNINGS", "ignore:resource_tracker:UserWarning")
    pool = context.Pool(int(workers), initializer=ignore_interrupts)
    try:
        record = _Schedule(pool, bar).run(jobs)
        pool.close()
        return record
    except BaseException:  # Ctrl-C, SIGTERM or a failed job: the workers stop now, not when their task ends
        pool.terminate()
        raise
    finally:
        pool.join()


class _Schedule:
    """The driver's side: which folders of the frames cache hold how many frames, which are being prepared, which
    jobs wait for them; one preparation per folder at a time (two tasks never write one folder)."""

    def __init__(self, pool, bar):
        self.pool, self.bar = pool, bar
        self.finished = queue.SimpleQueue()  # (kind, item, result or exception) from the pool's callbacks
        self.have = {}        # (cache, folder) -> frames known to be in the cache
        self.preparing = {}   # (cache, folder) -> frames its running preparation writes
        self.waiting = []     # jobs whose frame sets are not all in the cache
        self.running = self.prepared = 0

    def run(self, jobs) -> dict:
        self._add(jobs)
        while self.running:
            kind, item, outcome = self.finished.get()
            self.running -= 1
            if isinstance(outcome, BaseException):
                label = item.label if kind == "job" else item[1].label
                raise JobFailed(f"{label}: {type(outcome).__name__}: {outcome}") from outcome
            if kind == "prepare":
                key, frame_set = item
                del self.preparing[key]
                self.have[key] = max(self.have.get(key, 0), frame_set.frames)
                self.prepared += 1
                self._add(())
            else:
                self._add(item.land(outcome) or ())
            if self.bar is not None:
                self.bar.update()
        return {"prepared": self.prepared}

    def _add(self, jobs):
        """Queue new jobs; start the preparations they lack, then every waiting job whose frame sets are there."""
        self.waiting.extend(jobs)
        for job in self.waiting:
            for frame_set in job.frame_sets:
                self._need(job.cache, frame_set)
        still = []
        for job in self.waiting:
            if all(self._there(job.cache, frame_set) for frame_set in job.frame_sets):
                self._send("job", job, _job_in_worker, (job.work, job.cache, tuple(job.imports)))
            else:
                still.append(job)
        self.waiting = still

    def _key(self, cache, frame_set):
        return str(cache), str(frame_sets.layout(frame_set)[0])

    def _there(self, cache, frame_set) -> bool:
        key = self._key(cache, frame_set)
        return key not in self.preparing and self.have.get(key, 0) >= frame_set.frames

    def _need(self, cache, frame_set):
        """Start preparing a frame set unless its folder holds it or is being written (then it is looked at again
        when that preparation ends)."""
        key = self._key(cache, frame_set)
        if key in self.preparing or self.have.get(key, 0) >= frame_set.frames:
            return
        if frame_sets.cached_files(frame_set, cache) is not None:
            self.have[key] = frame_set.frames
            return
        self.preparing[key] = frame_set.frames
        self._send("prepare", (key, frame_set), _prepare_in_worker, (frame_set, cache))
        if self.bar is not None:
            self.bar.total += 1
            self.bar.refresh()

    def _send(self, kind, item, function, args):
        self.running += 1
        self.pool.apply_async(function, args, callback=lambda result: self.finished.put((kind, item, result)),
                              error_callback=lambda error: self.finished.put((kind, item, error)))


def _prepare_in_worker(frame_set, cache) -> None:
    """Worker: prepare a frame set into the frames cache, on one thread (as a Ray task does)."""
    with one_thread():
        frame_sets.prepare_into(frame_set, cache)


def _job_in_worker(work, cache, imports):
    """Worker: the job's policies imported, then `work(frames cache)` on one thread."""
    learners.import_policies(imports)
    with one_thread():
        return work(cache)
