"""Sweeps on Ray (a real local `ray.init(num_cpus=2)`) give the same results as the local process pool."""
import pytest

from cqp_env.runs.runner import sweep, sweep_tasks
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
