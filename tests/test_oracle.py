"""The hindsight oracle: above Θ = 1 where a planted unary bias leaves headroom, an exact surrogate gradient,
scores equal to the env's metrics, the `cqp-env oracle` file layout and resume, headroom and regret in the report."""
import dataclasses
import json

import numpy as np
import pytest

from cqp_env.cli import main
from cqp_env.experiments import flagship
from cqp_env.crf import LossWeights, random_problem, solve_relaxed
from cqp_env.core.metrics import frame_metrics
from cqp_env.oracle import (OracleBudget, class_weights, fit_oracle, loss_oracle, mean_env_loss, score, surrogate,
                            surrogate_problem)
from cqp_env.runs.report import write_report
from cqp_env.runs.runner import read_csv, run_one

QUICK = OracleBudget(fit_frames=4, batch=2, steps=40, restarts=1)
BIAS = [0, 0, 0, 2.0, 0, 0, 0]  # a building-logit bias: a fixed Θ can undo it through unary[building]


def problems(n=4, m=120, bias=None):
    return [random_problem(m, seed=s, bias=bias) for s in range(n)]


def test_oracle_is_never_below_frozen_and_clearly_above_it_under_a_planted_bias():
    plain = fit_oracle(problems(), budget=QUICK)
    assert plain.accuracy >= plain.frozen.accuracy
    biased = fit_oracle(problems(bias=BIAS), budget=QUICK)
    assert biased.accuracy > biased.frozen.accuracy + 0.1
    assert len(biased.restarts) == 2 and biased.restarts[0]["start"] == [1.0] * 21
    assert biased.accuracy == pytest.approx(np.mean(biased.frame_accuracy))


def test_surrogate_gradient_matches_central_differences():
    batch = [surrogate_problem(p) for p in problems(n=2, m=60)]
    theta = np.exp(0.3 * np.random.default_rng(0).standard_normal(21))
    value, grad = surrogate(batch, theta, reg=1e-3)
    step = 1e-5
    numeric = [(surrogate(batch, theta + step * e, reg=1e-3)[0] - surrogate(batch, theta - step * e, reg=1e-3)[0])
               / (2 * step) for e in np.eye(21)]
    np.testing.assert_allclose(grad, numeric, rtol=1e-5, atol=1e-8)
    assert 0 < value < 2


def test_surrogate_is_l_agree_against_the_ground_truth():
    problem = random_problem(60, seed=3)
    copy = surrogate_problem(problem)
    assert np.array_equal(copy.agree, problem.gt) and not copy.differ.any() and copy is not problem
    mu = solve_relaxed(copy, np.ones(21), tol=0.0, max_iter=25).mu  # the 25 updates the loss unrolls
    known = problem.gt >= 0
    expected = ((mu[known] - np.eye(7)[problem.gt[known]]) ** 2).sum() / known.sum() + 1e-3 * np.exp(2.0) * 21
    assert surrogate([copy], np.ones(21), reg=1e-3)[0] == pytest.approx(expected, rel=1e-9)


def test_scores_are_the_env_metrics_on_superpixels_and_on_pixels():
    frames = problems(n=3, m=50, bias=BIAS)
    theta = np.linspace(0.5, 1.5, 21)
    expected = [frame_metrics(p, solve_relaxed(p, theta, max_iter=25).labels)["accuracy"] for p in frames]
    np.testing.assert_allclose(score(frames, theta)[2], expected, rtol=1e-12)
    problem = dataclasses.replace(frames[0], superpixels=np.repeat(np.arange(50), 4).reshape(50, 4))
    pixels = np.random.default_rng(1).integers(0, 7, (50, 4)).astype(np.uint8)
    pixels[::3, 1] = 255
    labels = solve_relaxed(problem, theta, max_iter=25).labels
    metrics = frame_metrics(problem, labels, pixels)
    accuracy, macro_f1, _ = score([problem], theta, truth=[class_weights(problem, pixels)])
    assert (accuracy, macro_f1) == pytest.approx((metrics["accuracy"], metrics["macro_f1"]), rel=1e-12)


def test_loss_oracle_lowers_the_env_loss_from_unit_theta():
    frames, weights = problems(n=3, m=60), LossWeights()
    fit = loss_oracle(frames, weights, budget=QUICK)
    assert fit.objective < mean_env_loss(frames, np.ones(21), weights, grad=False)
    assert fit.objective == pytest.approx(np.mean([mean_env_loss([p], fit.theta, weights, grad=False) for p in frames]))


@pytest.fixture
def scenario(tiny_scenario_file):
    return tiny_scenario_file(learners=["frozen", "adagrad"], seeds=[0], recovery_frames=2)


def oracle_command(scenario, out, *extra):
    return main(["oracle", str(scenario), "--out", str(out), "--budget", "steps=15", "--budget", "restarts=1",
                 "--budget", "fit_frames=3", "--budget", "batch=2", *extra])


def test_command_writes_the_documented_layout_and_resumes(scenario, tmp_path):
    out = tmp_path / "out"
    assert oracle_command(scenario, out, "--seed", "0") == 0
    path = out / "tiny" / "oracle__seed0.json"
    result = json.loads(path.read_text())
    assert {"loss", "segments"} <= result.keys() and result["seed"] == 0
    assert [s["name"] for s in result["segments"]] == ["a", "b"]
    for segment, world in zip(result["segments"], (1, 2)):
        assert segment["frames"] == 3 and segment["world_seed"] == world
        assert {"oracle", "frozen"} <= segment["frame_accuracy"].keys()
        assert all(len(v) == 3 for v in segment["frame_accuracy"].values())
        assert {"accuracy", "macro_f1"} <= segment["frozen"].keys()
        assert {"accuracy", "macro_f1", "theta"} <= segment["oracle"].keys() and len(segment["oracle"]["theta"]) == 21
        assert {"accuracy", "macro_f1", "theta", "loss"} <= segment["loss_oracle"].keys()
        assert segment["oracle"]["accuracy"] >= segment["frozen"]["accuracy"]
    # the frames are the env's: Θ = 1 scores exactly what a frozen run of the same seed scored
    run_one(scenario, "frozen", 0, out, progress=False)
    frozen = read_csv(out / "tiny" / "frozen__seed0.csv")["accuracy"]
    np.testing.assert_allclose(frozen, sum((s["frame_accuracy"]["frozen"] for s in result["segments"]), []), rtol=1e-12)

    stamp = path.stat().st_mtime_ns
    assert oracle_command(scenario, out, "--seed", "0") == 0
    assert path.stat().st_mtime_ns == stamp  # resumed: nothing refitted
    assert oracle_command(scenario, out, "--seed", "0", "--force") == 0
    assert path.stat().st_mtime_ns != stamp
    assert not list(out.rglob("*.tmp"))


def test_report_shows_headroom_and_regret_when_oracle_files_exist(scenario, tmp_path):
    out = tmp_path / "out"
    for learner in ("frozen", "adagrad"):
        run_one(scenario, learner, 0, out, progress=False)
    assert "Headroom" not in write_report(out)
    assert oracle_command(scenario, out) == 0  # the scenario's seeds: [0]
    text = write_report(out)
    assert "Headroom" in text and "| a | 3 | 1 |" in text and "Regret" in text
    oracle = json.loads((out / "tiny" / "oracle__seed0.json").read_text())
    headroom = sum(np.sum(s["frame_accuracy"]["oracle"]) - np.sum(s["frame_accuracy"]["frozen"]) for s in oracle["segments"])
    frozen_row = text.split("Regret")[1].split("| frozen | 1 |")[1].split("\n")[0]
    assert frozen_row.strip(" |").split(" | ")[-1] == f"{headroom:.4f}"  # one seed, no interval; frozen's regret is the headroom
    folder = out / "tiny"
    assert (folder / "regret.png").stat().st_size > 10000 and "](regret.png)" in (folder / "report.md").read_text()


def test_report_shows_signal_quality_and_reads_oracle_files_written_without_it(scenario, tmp_path):
    out = tmp_path / "out"
    run_one(scenario, "frozen", 0, out, progress=False)
    assert oracle_command(scenario, out) == 0
    path = out / "tiny" / "oracle__seed0.json"
    oracle = json.loads(path.read_text())
    signal = oracle["segments"][0]["signal"]
    assert {"references", "headroom_share", "ranking"} <= signal.keys() and signal["ranking"]["thetas"] == 8
    text = write_report(out)
    assert "Signal quality" in text and "| a | 1 |" in text.split("Signal quality")[1]
    for segment in oracle["segments"]:
        del segment["signal"]  # as files written before signal quality was computed
    path.write_text(json.dumps(oracle))
    stamp = path.stat().st_mtime_ns
    assert oracle_command(scenario, out) == 0 and path.stat().st_mtime_ns == stamp  # still current: not refitted
    text = write_report(out)
    assert "Headroom" in text and "Regret" in text and "Signal quality" not in text


def test_worlds_from_a_range_are_those_a_run_of_the_same_seed_streams(scenario, tmp_path):
    out = tmp_path / "out"
    assert oracle_command(scenario, out, "--seed", "1", "--worlds", "training") == 0
    result = json.loads((out / "tiny.training" / "oracle__seed1.json").read_text())
    assert [s["world_seed"] for s in result["segments"]] == [1010, 1011]  # base + 10·k + i
    assert main(["run", str(scenario), "--out", str(out), "--learner", "frozen", "--seed", "1", "--worlds", "training"]) == 0
    frozen = read_csv(out / "tiny.training" / "frozen__seed1.csv")["accuracy"]
    np.testing.assert_allclose(frozen, sum((s["frame_accuracy"]["frozen"] for s in result["segments"]), []), rtol=1e-12)


def test_the_flagship_table_is_the_runs_and_oracle_files_over_the_recovery_window(tmp_path, tiny_scenario_file):
    scenario = tiny_scenario_file(learners=["frozen", "adagrad"], seeds=[0, 1, 2], recovery_frames=2)
    out = tmp_path / "out"
    for seed in (0, 1, 2):
        for learner in ("frozen", "adagrad"):
            run_one(scenario, learner, seed, out, progress=False)
    assert oracle_command(scenario, out) == 0
    summary = flagship.loss_summary(out)
    assert summary["seeds"] == [0, 1, 2]
    for k, seed in enumerate(summary["seeds"]):
        oracle = json.loads((out / "tiny" / f"oracle__seed{seed}.json").read_text())
        after = oracle["segments"][1]["frame_accuracy"]            # the switch is at frame 3, the window 2 frames
        assert summary["oracle"][k] == pytest.approx(np.mean(after["oracle"][:2]))
        frozen = read_csv(out / "tiny" / f"frozen__seed{seed}.csv")
        assert summary["frozen"][k] == pytest.approx(np.mean(frozen["accuracy"][3:5]))  # the oracle's frozen is the run's
        adagrad = json.loads((out / "tiny" / f"adagrad__seed{seed}.json").read_text())["recovery"]
        assert summary["learners"]["adagrad"]["gain"][k] == pytest.approx(adagrad - summary["frozen"][k])
    decision = summary["learners"]["adagrad"]["decision"]
    assert decision["n"] == 3 and decision["verdict"] in ("better", "worse", "equivalent", "undecided")
    assert "decision" not in summary["learners"]["frozen"]
    text = flagship.markdown({"thesis": summary})
    assert "| adagrad | " in text and f"{decision['verdict']} |" in text and "| baseline | — |" in text
    assert "Decided against the frozen Θ: thesis " in text and "paired" in text


def test_the_flagship_run_gives_every_tuned_learner_and_the_oracle_and_resumes(tmp_path, tiny_scenario_file):
    from cqp_env.runs.learner_specs import tuned_specs

    switch = tiny_scenario_file(recovery_frames=2)
    budget = ("--budget", "steps=5", "--budget", "restarts=0", "--budget", "fit_frames=2", "--budget", "batch=2")
    folder = flagship.run_flagship(tmp_path / "out", 3, [0], ("thesis",), switch, oracle_options=budget)["thesis"]
    files = sorted(p.name for p in (folder / "flagship_3.evaluation").glob("*.json"))
    assert len(files) == 1 + len(tuned_specs("thesis")) + 1 and "oracle__loss=thesis__seed0.json" in files
    before = {p: p.stat().st_mtime_ns for p in folder.rglob("*.json")}
    flagship.run_flagship(tmp_path / "out", 3, [0], ("thesis",), switch, oracle_options=budget)
    assert {p: p.stat().st_mtime_ns for p in folder.rglob("*.json")} == before   # read back, not rerun


def test_an_oracle_file_of_another_frame_count_or_budget_is_set_aside_and_refitted(tmp_path, tiny_scenario_file, capsys):
    longer = tiny_scenario_file(learners=["frozen"], seeds=[0], recovery_frames=2, frames=(3, 4))
    out = tmp_path / "out"
    assert oracle_command(longer, out, "--seed", "0") == 0
    path = out / "tiny" / "oracle__seed0.json"
    first = json.loads(path.read_text())
    assert oracle_command(longer, out, "--seed", "0") == 0 and "exists, skipped" in capsys.readouterr().out
    shorter = tiny_scenario_file(learners=["frozen"], seeds=[0], recovery_frames=2, frames=(3, 3))
    assert oracle_command(shorter, out, "--seed", "0") == 0               # the same file name, fewer frames
    assert "oracle__seed0.json: result of another setting" in capsys.readouterr().err
    refitted = json.loads(path.read_text())
    assert [s["frames"] for s in refitted["segments"]] == [3, 3] and refitted["key"] != first["key"]
    assert json.loads((out / "tiny" / "superseded" / first["key"] / path.name).read_text()) == first
    assert oracle_command(shorter, out, "--seed", "0", "--budget", "steps=16") == 0   # another budget: refitted
    assert json.loads(path.read_text())["budget"]["steps"] == 16
