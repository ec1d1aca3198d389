"""`cqp-env tune-learners --backend ray` (a real local `ray.init`): its trials run as Ray jobs whose scores come back
as values, the driver alone writing the journals and specs, and the searches are the local backend's, trial by
trial, for the same seeds."""
import pytest
import yaml

from cqp_env.cli import main

pytest.importorskip("ray")

# frames that must travel: a rendered source (prepared on the cluster, put into the object store) beside random
# problems, on training worlds
SCENARIO = """\
name: training_frames_tiny
segments:
  - {name: street, source: "synthetic:urban-traffic?resolution=0.17", frames: 2, seed: 0}
  - {name: bias, problems: {m: 60, bias: [0, 0, 0, 1.5, 0, 0, 0]}, frames: 3, seed: 1}
env: {B: 1, iterations: 8}
worlds: training
"""


def _trials(journal):
    """(number, state, params, value) of every trial in a search journal."""
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    study = optuna.load_study(study_name="tune-loss", storage=JournalStorage(JournalFileBackend(str(journal))))
    return [(t.number, t.state.name, t.params, t.value) for t in study.trials]


def test_tune_learners_on_ray_searches_as_the_local_backend_does(tmp_path):
    import ray

    scenario = tmp_path / "training.yaml"
    scenario.write_text(SCENARIO)
    cache = tmp_path / "cache"  # one frames cache: the Ray driver lands the frames the cluster prepared;
    # the local backend then reads them
    args = ["tune-learners", "--scenario", str(scenario), "--loss", "thesis", "--learner", "sgd", "--learner",
            "adagrad-reset", "--trials", "3", "--workers", "1", "--choose", "0", "--score", "1", "--cache", str(cache)]
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        assert main([*args, "--out", str(tmp_path / "ray"), "--backend", "ray"]) == 0
    finally:
        ray.shutdown()
    assert sorted(p.name for p in (cache / "prepared").iterdir())  # prepared on a worker, written by the driver
    assert main([*args, "--out", str(tmp_path / "local")]) == 0
    on_ray, local = (yaml.safe_load((tmp_path / out / "learners.yaml").read_text()) for out in ("ray", "local"))
    for data in (on_ray, local):
        del data["provenance"]["written"], data["provenance"]["command"]
    assert on_ray == local
    for name in ("sgd", "adagrad-reset"):
        journal = f"thesis/{name}.yaml.journal"
        ray_trials = _trials(tmp_path / "ray" / journal)
        assert len(ray_trials) == 3 and all(state == "COMPLETE" for _, state, _, _ in ray_trials)
        assert ray_trials == _trials(tmp_path / "local" / journal)
        assert len({str(params) for _, _, params, _ in ray_trials}) == 3  # three settings, each scored
