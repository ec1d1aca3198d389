"""Decoded prepared frames kept per process (cqp_env.perception.cache.read_problem): each file decoded once while
unchanged, bounded, and no caller's change reaching another's."""
from __future__ import annotations

import json
import os

import numpy as np
import pytest

from cqp_env.core.problem import FrameProblem
from cqp_env.crf import random_problem
from cqp_env.online.env import SegmentationStream
from cqp_env.perception import cache
from cqp_env.perception.cache import read_problem


@pytest.fixture()
def decodes(monkeypatch):
    """A fresh cache and a count of the files FrameProblem.load decodes."""
    monkeypatch.setattr(cache, "_DECODED", type(cache._DECODED)())
    calls = []
    load = FrameProblem.load.__func__

    def counted(cls, path):
        calls.append(os.path.basename(path))
        return load(cls, path)

    monkeypatch.setattr(FrameProblem, "load", classmethod(counted))
    return calls


def saved(tmp_path, name, seed, m=60):
    problem = random_problem(m, seed=seed)
    problem.meta["name"] = name
    return problem.save(tmp_path / f"{name}.npz"), problem


def test_a_file_is_decoded_once_and_each_caller_gets_its_own_meta(tmp_path, decodes):
    path, original = saved(tmp_path, "a", 1)
    first, second = read_problem(path), read_problem(path)
    assert decodes == ["a.npz"]
    np.testing.assert_array_equal(first.unary, original.unary)
    first.meta["segment"] = "changed"
    assert "segment" not in second.meta and read_problem(path).meta == original.meta
    with pytest.raises(ValueError, match="read-only"):
        first.unary[0, 0] = 5.0


def test_a_rewritten_file_is_decoded_again(tmp_path, decodes):
    path, _ = saved(tmp_path, "a", 1)
    read_problem(path)
    replacement = random_problem(70, seed=2)
    replacement.save(path)  # written atomically: a new file in its place
    assert read_problem(path).m == 70 and decodes == ["a.npz", "a.npz"]


def test_the_least_recently_read_frames_go_beyond_the_bound(tmp_path, decodes, monkeypatch):
    paths = [saved(tmp_path, name, seed)[0] for seed, name in enumerate("abc")]
    one = sum(array.nbytes for array in vars(read_problem(paths[0])).values() if isinstance(array, np.ndarray))
    monkeypatch.setattr(cache, "PROBLEM_MEMORY_BYTES", 2 * one + one // 2)  # room for two
    read_problem(paths[1])
    read_problem(paths[0])  # a is now the most recent
    read_problem(paths[2])  # b goes
    read_problem(paths[0])
    read_problem(paths[1])
    assert decodes == ["a.npz", "b.npz", "c.npz", "b.npz"]


def test_runs_on_one_prepared_world_in_one_process_decode_its_frames_once(tmp_path, decodes):
    folder = tmp_path / "prepared"
    folder.mkdir()
    for i in range(4):
        problem = random_problem(80, seed=i)
        problem.meta.update(position=i, settings_hash="h")
        problem.save(cache.frame_path(folder, i))
    (folder / cache.MANIFEST).write_text(json.dumps({"frames": 4, "has_scans": True}))
    # checked as prepare_source checks a cache before a run, then read by three runs
    assert all(cache.cached_problem(cache.frame_path(folder, i), i, "h") is not None for i in range(4))
    scenario = {"name": "p", "env": {"B": 2}, "segments": [{"name": "s", "source": f"prepared:{folder}", "frames": 4}]}
    for seed in range(3):
        env = SegmentationStream(scenario)
        env.reset(seed=seed)
        while not env.step(np.zeros(21))[2]:
            pass
    assert sorted(decodes) == [f"frame_{i:06d}.npz" for i in range(4)]
