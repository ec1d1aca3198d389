"""Sweeps and oracles on Ray (a real local `ray.init`) give the same results as the local backend; a job that raises
stops the work naming it, and a node with other code is refused with both digests named."""
import functools
import json
import operator

import yaml

import pytest

from cqp_env.cli import main
from cqp_env.runs import oracle_fits, ray_backend
from cqp_env.runs.code_digest import CodeMismatch, code_digest
from cqp_env.runs.frame_sets import world_frame_sets
from cqp_env.runs.runner import sweep, sweep_tasks
from cqp_env.scenarios import load_scenario
from test_runner import RUNS, assert_same_results, results


def test_local_pool_and_ray_sweeps_give_identical_results(tmp_path, tiny_scenario_file):
    pytest.importorskip("ray")
    scenario = tiny_scenario_file(**RUNS, frames=(4, 4))
    tasks_local = sweep_tasks([scenario], ["frozen", "adagrad"], [0, 1], tmp_path / "local")
    tasks_ray = sweep_tasks([scenario], ["frozen", "adagrad"], [0, 1], tmp_path / "ray")
    sweep(tasks_local, backend="local", workers=2, progress=False)
    sweep(tasks_ray, backend="ray", workers=2, progress=False)
    local, on_ray = results(tmp_path / "local"), results(tmp_path / "ray")
    assert len(local) == 4
    assert_same_results(local, on_ray)


def test_oracles_on_ray_equal_the_local_ones_and_a_failing_job_is_named(tmp_path, tiny_scenario_file):
    """`cqp-env oracle --backend ray` writes the local backend's files; a job that raises stops run_jobs with a
    JobFailed naming the job and the error, not retried."""
    ray = pytest.importorskip("ray")
    scenario = tiny_scenario_file(learners=["frozen"], seeds=[0, 1], recovery_frames=2)
    budget = ["--budget", "steps=10", "--budget", "restarts=0", "--budget", "fit_frames=3", "--budget", "batch=2"]
    assert main(["oracle", str(scenario), "--out", str(tmp_path / "local"), *budget, "--workers", "1"]) == 0
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        assert main(["oracle", str(scenario), "--out", str(tmp_path / "ray"), *budget, "--backend", "ray"]) == 0
        broken = ray_backend.Job("run OUT/tiny/broken__seed0", [], tmp_path / "cache",
                                 functools.partial(operator.truediv, 1, 0), print)
        with pytest.raises(ray_backend.JobFailed, match=r"run OUT/tiny/broken__seed0: .*TypeError"):
            ray_backend.run_jobs([broken])
    finally:
        ray.shutdown()
    for seed in (0, 1):
        name = f"tiny/oracle__seed{seed}.json"
        assert json.loads((tmp_path / "ray" / name).read_text()) == json.loads((tmp_path / "local" / name).read_text())


def test_a_node_with_other_code_is_refused_naming_both_digests():
    with pytest.raises(CodeMismatch, match=rf"digest {code_digest()}.*digest 0123456789abcdef"):
        ray_backend._remote_job(None, "0123456789abcdef", ())


def test_an_oracle_file_is_one_ray_job_per_segment_each_sent_the_frames_it_reads(tmp_path):
    """Segment k's job reads its own frame set, the one it blends in from, and the first segment's (a reset reads
    its first frame), never the others: the world's segments are independent tasks."""
    sources = ("urban-traffic", "pedestrian-zone", "rural")
    segments = [{"name": f"s{k}", "source": f"synthetic:{name}?resolution=0.17", "frames": 2, "seed": 5 + k}
                for k, name in enumerate(sources)]
    segments[2]["join"] = {"gradual": 1}
    path = tmp_path / "three.yaml"
    path.write_text(yaml.safe_dump({"name": "three", "segments": [*segments, {**segments[1], "name": "s3"}],
                                    "env": {"B": 1}}))
    scenario = load_scenario(path)
    jobs = oracle_fits.oracle_jobs([oracle_fits.OracleFile(tmp_path / "oracle.json", scenario, 0, tmp_path / "cache")])
    world = world_frame_sets(scenario, 0)
    assert len(world) == 3  # the fourth segment reads the second's source in the same world
    assert [job.label.rsplit(" ", 1)[1] for job in jobs] == ["s0", "s1", "s2", "s3"]
    assert [job.frame_sets for job in jobs] == [[world[0]], [world[0], world[1]], [world[0], world[1], world[2]],
                                                [world[0], world[1]]]
