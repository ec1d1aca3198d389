"""`cqp-env tune-loss`: the search runs, resumes, scores its choice on held-out worlds and writes a loss file."""
import numpy as np
import pytest
import yaml

from cqp_env.cli import main
from cqp_env.runs.learner_specs import read_learner_specs, tuned_specs
from cqp_env.crf.loss_file import read_loss_file, resolve_loss
from cqp_env.runs.tune_learners import tunable
from cqp_env.runs.tune_loss import LearnerSearch, LossSearch, score, training_scenarios, tune

TRAINING = {"name": "training_tiny", "worlds": "training", "env": {"B": 3},
            "segments": [{"name": "day", "problems": {"m": 60}, "frames": 5, "seed": 0},
                         {"name": "bias", "problems": {"m": 60, "bias": [0, 0, 0, 1.5, 0, 0, 0]}, "frames": 5,
                          "seed": 1}]}


@pytest.fixture()
def training(tmp_path):
    path = tmp_path / "training.yaml"
    path.write_text(yaml.safe_dump(TRAINING))
    return path


def test_the_search_starts_from_the_thesis_resumes_and_writes_a_loss_file_with_its_record(training, tmp_path):
    out = tmp_path / "loss.yaml"
    record = tune([training], out, trials=3, workers=1, choose=[0, 1], held_out=[2], command="test", progress=False)
    search = LossSearch()
    thesis = score(training_scenarios([training]), search.setting(search.first()), [0, 1])
    assert record["thesis_value"] == pytest.approx(thesis, abs=1e-12)  # trial 0, computed in a worker
    assert record["trials"] == {"complete": 3, "failed": 0} and record["best_value"] >= thesis
    weights, provenance = read_loss_file(out)
    assert provenance == record and resolve_loss(str(out)).weights == weights
    tuned = search.setting(_best_params(out))
    assert tuned.learner == record["learner"] and tuned.weights == weights
    held = score(training_scenarios([training]), tuned, [2])
    assert record["held_out_score"]["tuned"] == pytest.approx(held, abs=1e-12)
    assert record["held_out"]["world_seeds"] == {"training_tiny": [[1020, 1021]]}

    again = tune([training], out, trials=4, workers=1, choose=[0, 1], held_out=[2], progress=False)
    assert again["trials"]["complete"] == 4 and again["thesis_value"] == record["thesis_value"]
    assert again["best_value"] >= record["best_value"]
    with pytest.raises(ValueError, match=r"loss.yaml.journal: holds a search over"):
        tune([training], out, trials=4, workers=1, choose=[0], held_out=[2], progress=False)


def test_a_learner_gets_the_same_budget_for_its_own_rate_under_a_fixed_loss(training, tmp_path):
    out = tmp_path / "adagrad.yaml"
    assert main(["tune-loss", "--scenario", str(training), "--out", str(out), "--learner", "adagrad",
                 "--loss", "thesis-per-step", "--trials", "3", "--workers", "1", "--choose", "0-1",
                 "--score", "2"]) == 0
    written = yaml.safe_load(out.read_text())
    record = written["provenance"]
    search = LearnerSearch("adagrad", "thesis-per-step")
    defaults = score(training_scenarios([training]), search.setting({"lr": 0.037}), [0, 1])
    assert record["defaults_value"] == pytest.approx(defaults, abs=1e-12) and record["best_value"] >= defaults
    assert written["learner"].startswith("adagrad:lr=") and written["loss"]["name"] == "thesis-per-step"
    assert set(record["space"]) == {"lr"} and record["space"]["lr"][:2] == pytest.approx([0.037 / 30, 0.037 * 30])
    assert main(["tune-loss", "--scenario", str(training), "--out", str(out), "--learner", "frozen",
                 "--loss", "thesis"]) == 2


def test_learners_without_lr_tune_the_hyperparameter_that_sets_their_step():
    cocob, vsgd = LearnerSearch("cocob", "thesis"), LearnerSearch("vsgd", "thesis")
    assert cocob.first() == {"alpha": 100.0} and vsgd.first() == {"lr_max": 1.0}
    assert cocob.setting({"alpha": 12.5}).learner == "cocob:alpha=12.5"
    assert "frozen" not in tunable() and {"cocob", "vsgd", "sgd", "adagrad-reset"} <= set(tunable())


def test_tune_learners_gives_each_learner_one_budget_gathers_the_specs_and_reads_finished_searches_back(
        training, tmp_path):
    out = tmp_path / "tuned"
    args = ["tune-learners", "--scenario", str(training), "--out", str(out), "--loss", "thesis", "--learner", "sgd",
            "--learner", "cocob", "--trials", "2", "--workers", "1", "--choose", "0-1", "--score", "2"]
    assert main(args) == 0
    specs = tuned_specs("thesis", out / "learners.yaml")
    for name in ("sgd", "cocob"):
        record = yaml.safe_load((out / "thesis" / f"{name}.yaml").read_text())
        assert specs[name] == record["learner"] and record["provenance"]["trials"]["complete"] == 2
    assert specs["cocob"].startswith("cocob:alpha=") and tuned_specs("tuned", out / "learners.yaml") == {}
    searched = (out / "thesis" / "sgd.yaml").stat().st_mtime_ns
    assert main(args) == 0  # finished with the same budget and seeds: read back, not searched again
    assert (out / "thesis" / "sgd.yaml").stat().st_mtime_ns == searched
    data = read_learner_specs(out / "learners.yaml")
    data["losses"]["thesis"]["digest"] = "0" * 16  # the loss's weights changed since: its specs are stale
    (out / "learners.yaml").write_text(yaml.safe_dump(data))
    assert tuned_specs("thesis", out / "learners.yaml") == {}
    (out / "learners.yaml").write_text("losses: {thesis: {learners: {}}}")
    with pytest.raises(ValueError, match=r"learners.yaml: losses.thesis must hold `digest` and `learners`"):
        tuned_specs("thesis", out / "learners.yaml")
    assert main([*args[:-2], "--learner", "frozn"]) == 2


def _best_params(out):
    """The best trial's parameters, read back from the journal beside the loss file."""
    import optuna

    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    storage = JournalStorage(JournalFileBackend(str(out) + ".journal"))
    return optuna.load_study(study_name="tune-loss", storage=storage).best_params


def test_bad_input_is_one_message_and_exit_2(training, tmp_path, capsys):
    fixed = tmp_path / "fixed.yaml"
    fixed.write_text(yaml.safe_dump({**TRAINING, "worlds": "fixed"}))
    assert main(["tune-loss", "--scenario", str(fixed), "--out", str(tmp_path / "x.yaml")]) == 2
    assert "takes its worlds from the training range" in capsys.readouterr().err
    assert main(["tune-loss", "--scenario", str(training), "--out", str(tmp_path / "x.yaml"),
                 "--choose", "0-3", "--score", "3-5"]) == 2
    assert "must be non-empty and disjoint" in capsys.readouterr().err
    assert main(["tune-loss", "--scenario", str(training), "--out", str(tmp_path / "x.yaml"), "--choose", "a"]) == 2
    assert "--choose must be K-K" in capsys.readouterr().err
    assert not np.any([p.name.startswith("x.yaml") for p in tmp_path.iterdir()])


def test_the_shipped_training_scenarios_see_only_training_drives_on_training_worlds():
    from pathlib import Path

    shipped = sorted((Path(__file__).parents[1] / "scenarios" / "training").glob("*.yaml"))
    assert shipped
    for scenario in training_scenarios(shipped):
        profiles = {segment.spec.argument for segment in scenario.segments}
        assert profiles <= {"drive-0048", "drive-0091", "drive-0106"}, (scenario.name, profiles)
        assert len(scenario.segments) > 1, "switches among them, so that a rate of zero does not win by default"


def test_a_mistyped_loss_name_gets_the_names_and_a_close_match():
    with pytest.raises(ValueError, match=r"loss 'thesiss': no loss file thesiss, and not one of thesis, "
                                         r"thesis-per-step, tuned \(did you mean 'thesis'\?\)"):
        resolve_loss("thesiss")
