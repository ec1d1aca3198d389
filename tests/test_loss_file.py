"""Named losses, loss files and the regulariser's share of a per-frame step (thesis Eq. 4.10, Algorithm 6)."""
import json

import numpy as np
import pytest
import yaml

from cqp_env.crf import LossWeights, loss
from cqp_env.crf.random_problem import random_problem
from cqp_env.online.env import SegmentationStream
from cqp_env.crf.loss_file import BUILT_IN, read_loss_file, resolve_loss, weights_mapping, write_loss_file
from cqp_env.runs.runner import run_one
from cqp_env.scenarios import ScenarioError, load_scenario

TABLE_4_1 = {"alpha": (0.47, 8.00, 0.0, 0.0, 0.20, 0.30, 0.0), "lam": (1.50, 0.47, 0.50, 0.75, 0.50, 3.00, 0.0),
             "lam_laser": 2.0, "reg": 1.0}
REG_AT_ONES = 21 * np.exp(2.0)  # ‖exp Θ‖² at Θ = 1


ONE = {"frames": (8,), "B": 3, "iterations": None}  # one segment of 8 frames, the env's own iterations


def test_the_named_losses_are_table_4_1_with_one_regulariser_per_window_or_per_step():
    assert BUILT_IN["thesis"] == LossWeights(**TABLE_4_1, reg_share="window")
    assert BUILT_IN["thesis-per-step"] == LossWeights(**TABLE_4_1, reg_share="step")
    assert resolve_loss().name == "thesis"
    assert resolve_loss("thesis", {"reg": 0.1, "alpha": [0, 1, 0, 0, 0, 0, 0]}).weights.reg == 0.1


@pytest.mark.parametrize("share, window, seen, factor", [("step", 5, 9, 1.0), ("window", 5, 9, 0.2),
                                                         ("window", 2, 2, 0.5), ("seen", 5, 9, 1 / 9)])
def test_a_step_carries_its_share_of_the_regulariser(share, window, seen, factor):
    problem, theta = random_problem(60, seed=3), np.ones(21)
    weights = LossWeights(reg_share=share)
    data = loss(problem, theta, weights=LossWeights(reg=0.0))
    stepped = loss(problem, theta, weights=weights.step_weights(window=window, seen=seen))
    assert stepped == pytest.approx(data + factor * REG_AT_ONES, rel=1e-12)


def test_the_env_steps_with_one_regulariser_per_window_under_thesis_and_a_whole_one_under_per_step(tiny_scenario):
    """Θ stays at 1 (zero actions), so the two readings differ by exactly (1 − 1/b)·‖exp Θ‖² on every step of a
    window of b steps (b = min(B, w + 1) = 1, 2, 3, 3, …)."""
    observed = {}
    for name in ("thesis", "thesis-per-step"):
        env = SegmentationStream(tiny_scenario(**ONE), loss=name)
        obs, _ = env.reset(seed=0)
        losses, windows = [float(obs["loss"][0])], [len(env.order)]
        for _ in range(env.n_steps - 1):
            obs, *_ = env.step(np.zeros(21))
            losses.append(float(obs["loss"][0]))
            windows.append(len(env.order))
        observed[name] = (np.array(losses), np.array(windows))
    (window_loss, b), (step_loss, b_step) = observed["thesis"], observed["thesis-per-step"]
    assert np.array_equal(b, b_step) and b.tolist()[:6] == [1, 2, 2, 3, 3, 3]
    np.testing.assert_allclose(step_loss - window_loss, (1 - 1 / b) * REG_AT_ONES, rtol=1e-10)


def test_a_loss_file_round_trips_and_names_every_bad_key(tmp_path):
    weights = LossWeights(alpha=(1, 2, 3, 4, 5, 6, 0), lam=(6, 5, 4, 3, 2, 1, 0), reg=0.05, reg_share="seen")
    path = write_loss_file(tmp_path / "loss.yaml", weights, {"command": "by hand"})
    assert read_loss_file(path) == (weights, {"command": "by hand"})
    choice = resolve_loss(str(path))
    assert choice.weights == weights and choice.path == str(path) and choice.provenance == {"command": "by hand"}
    assert choice.digest != resolve_loss("thesis").digest
    good = yaml.safe_load(path.read_text())
    bad = {"unknown key 'gamma'": {**good, "gamma": 1},
           "missing key 'provenance'": {k: v for k, v in good.items() if k != "provenance"},
           "alpha[6] (unknown) must be 0": {**good, "alpha": [1, 2, 3, 4, 5, 6, 7]},
           "lam must be 7 numbers": {**good, "lam": [1, 2]},
           "reg_share must be one of step, window, seen, got 'all'": {**good, "reg_share": "all"},
           "LossWeights.reg must be a finite number ≥ 0": {**good, "reg": -1}}
    for message, data in bad.items():
        (tmp_path / "bad.yaml").write_text(yaml.safe_dump(data))
        with pytest.raises(ValueError, match=f"bad.yaml: .*{message}".replace("(", r"\(").replace(")", r"\)")
                           .replace("[", r"\[").replace("]", r"\]")):
            read_loss_file(tmp_path / "bad.yaml")


def test_scenarios_name_their_loss_and_a_bad_one_is_an_error_naming_the_key(tmp_path, tiny_scenario):
    assert load_scenario(tiny_scenario(**ONE)).env.loss == "thesis"
    write_loss_file(tmp_path / "mine.yaml", LossWeights(reg=0.5), {"command": "by hand"})
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(tiny_scenario(**ONE, env=dict(loss="mine.yaml"))))  # relative to the scenario file
    loaded = load_scenario(path)
    assert loaded.env.loss == str(tmp_path / "mine.yaml")
    assert SegmentationStream(loaded).loss_weights.reg == 0.5
    path.write_text(yaml.safe_dump(tiny_scenario(**ONE, env=dict(loss="thesis-per-stepp"))))
    with pytest.raises(ScenarioError, match=r"scenario.yaml:\d+: env.loss: invalid loss .*thesis-per-stepp"):
        load_scenario(path)
    path.write_text(yaml.safe_dump(tiny_scenario(**ONE, env=dict(loss="thesis", loss_weights={"reg_share": "frame"}))))
    with pytest.raises(ScenarioError, match=r"env.loss_weights: invalid loss .*reg_share must be one of"):
        load_scenario(path)
    with pytest.raises(ValueError, match="SegmentationStream: loss='nowhere.yaml': loss 'nowhere.yaml': no loss file nowhere.yaml"):
        SegmentationStream(tiny_scenario(**ONE), loss="nowhere.yaml")


def test_a_result_records_the_loss_that_ran(tmp_path, tiny_scenario):
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(tiny_scenario(**{**ONE, "frames": (4,)})))
    summary = run_one(path, "adagrad", seed=0, out_dir=tmp_path, progress=False,
                      env_options={"loss": "thesis-per-step", "loss_weights": {"reg": 0.25}})
    record = json.loads(json.dumps(summary["loss"]))
    assert record["name"] == "thesis-per-step" and record["overrides"] == {"reg": 0.25}
    assert record["weights"] == weights_mapping(LossWeights(**{**TABLE_4_1, "reg": 0.25}, reg_share="step"))
    assert record["digest"] == resolve_loss("thesis-per-step", {"reg": 0.25}).digest
