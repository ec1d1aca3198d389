"""The local backend's schedule (cqp_env.runs.local_backend): frame sets prepared as pool tasks, one per folder at a
time, a job sent only once its frames are in the cache, jobs a landing asks for run too, a job that raises is named;
and a sweep from nothing prepared on a pool of two gives the runs of one process."""
import contextlib
import functools
import operator
import threading
import time
from multiprocessing.pool import ThreadPool

import pytest

from cqp_env.runs import frame_sets, local_backend
from cqp_env.runs.frame_sets import FrameSet
from cqp_env.runs.local_backend import _Schedule, run_jobs_local
from cqp_env.runs.ray_backend import Job, JobFailed
from cqp_env.runs.runner import sweep, sweep_tasks
from test_runner import RUNS, assert_same_results, results


class _FakeCache:
    """Frame folders as counts, prepared slowly, noting any two preparations of one folder at the same time."""

    def __init__(self):
        self.frames, self.active, self.log, self.overlaps = {}, set(), [], []
        self.lock = threading.Lock()

    def layout(self, frame_set):
        return frame_set.spec, frame_set.frames, False

    def cached_files(self, frame_set, cache):
        return ["file"] * frame_set.frames if self.frames.get(frame_set.spec, 0) >= frame_set.frames else None

    def prepare_into(self, frame_set, cache):
        with self.lock:
            if frame_set.spec in self.active:
                self.overlaps.append(frame_set.spec)
            self.active.add(frame_set.spec)
        time.sleep(0.05)
        with self.lock:
            self.active.discard(frame_set.spec)
            self.frames[frame_set.spec] = max(self.frames.get(frame_set.spec, 0), frame_set.frames)
            self.log.append((frame_set.spec, frame_set.frames))


def test_each_folder_is_prepared_once_at_a_time_and_a_job_waits_for_its_frames(tmp_path, monkeypatch):
    fake = _FakeCache()
    fake.frames["kept"] = 5  # already in the cache: never prepared
    for name in ("layout", "cached_files", "prepare_into"):
        monkeypatch.setattr(frame_sets, name, getattr(fake, name))
    monkeypatch.setattr(local_backend, "one_thread", contextlib.nullcontext)
    seen, landed = [], []

    def work(needs, label, cache):
        seen.append((label, all(fake.frames.get(s.spec, 0) >= s.frames for s in needs)))
        return label

    def job(label, *needs, then=()):
        def land(result):
            landed.append(result)
            return list(then)
        return Job(label, list(needs), tmp_path, functools.partial(work, list(needs), label), land)

    world_a, world_b, kept = FrameSet("a", 0, 3), FrameSet("b", 0, 3), FrameSet("kept", 0, 5)
    longer_a = FrameSet("a", 0, 6)  # a later job reads more frames of folder a: prepared again, after the first
    jobs = [job("a1", world_a, kept), job("a2", world_a, kept, then=[job("a3", longer_a)]), job("b1", world_b)]
    with ThreadPool(2) as pool:
        record = _Schedule(pool, None).run(jobs)
    assert sorted(landed) == ["a1", "a2", "a3", "b1"]
    assert all(ready for _, ready in seen), seen
    assert not fake.overlaps
    assert sorted(fake.log) == [("a", 3), ("a", 6), ("b", 3)] and fake.log.index(("a", 3)) < fake.log.index(("a", 6))
    assert record == {"prepared": 3}


def test_a_job_that_raises_stops_the_pool_naming_it(tmp_path):
    broken = Job("run OUT/tiny/broken__seed0", [], tmp_path / "cache", functools.partial(operator.truediv, 1, 0),
                 print)
    with pytest.raises(JobFailed, match=r"run OUT/tiny/broken__seed0: TypeError"):
        run_jobs_local([broken], workers=2)


def test_a_pool_sweep_from_nothing_prepared_gives_the_runs_of_one_process(tmp_path, tiny_scenario_file):
    scenario = tiny_scenario_file(**RUNS, frames=(3, 3))
    sweep(sweep_tasks([scenario], ["frozen", "adagrad"], [0, 1], tmp_path / "pool"), workers=2, progress=False)
    sweep(sweep_tasks([scenario], ["frozen", "adagrad"], [0, 1], tmp_path / "one"), workers=1, progress=False)
    pool, one = results(tmp_path / "pool"), results(tmp_path / "one")
    assert len(pool) == 4
    assert_same_results(pool, one)
