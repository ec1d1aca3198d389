"""`cqp-env contest`: a user's policy loaded with --import from another folder and run on two workers, the
fixed shape of contest.json against scipy, resume, an edited policy rerun, the sequential mode, bad input."""
import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from scipy import stats

from cqp_env.cli import main

POLICY = textwrap.dedent('''
    import numpy as np

    import learners
    from learners.protocol import Interval


    @learners.register("sign-sgd-test")
    class SignSGD(learners.Learner):
        """Moves every parameter a fixed step against the sign of its gradient."""

        constraints = {"lr": Interval(0.0, None, "neither")}

        def __init__(self, lr=0.01):
            super().__init__(lr=lr)

        def init_state(self, theta0):
            return {}

        def update(self, obs, grad):
            return -self.hyper["lr"] * np.sign(grad)
    ''')


def _contest(tmp_path, policy, *extra):
    """The command as a user runs it, in a fresh process started in another folder."""
    command = [sys.executable, "-m", "cqp_env.cli", "contest", "problems_switch_small", "--learners", "adagrad",
               "sign-sgd-test:lr=0.02", "--import", str(policy), "--n-worlds", "3", "--workers", "2",
               "--out", str(tmp_path / "out"), *extra]
    return subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=600)


def test_contest_with_an_imported_policy(tmp_path):
    folder = tmp_path / "elsewhere"
    folder.mkdir()
    policy = folder / "my_policy.py"
    policy.write_text(POLICY)
    done = _contest(tmp_path, policy)
    assert done.returncode == 0, done.stderr
    assert "| sign-sgd-test:lr=0.02 | `sign-sgd-test:lr=0.02` (as given) | 3 |" in done.stdout
    record = json.loads((tmp_path / "out" / "contest.json").read_text())
    assert set(record) >= {"scenario", "baseline", "metric", "delta", "alpha", "learners"}
    assert record["baseline"] == "frozen" and record["metric"] == "recovery" and record["delta"] == 0.01
    for row in record["learners"].values():
        assert set(row) >= {"n", "mean", "low", "high", "wilcoxon_p", "verdict", "worlds_needed", "per_world"}
        assert [u["run_seed"] for u in row["per_world"]] == [0, 1, 2]
        d = np.array([u["value"] - u["baseline_value"] for u in row["per_world"]])
        low, high = stats.t.interval(0.95, len(d) - 1, loc=d.mean(), scale=stats.sem(d))
        assert row["mean"] == pytest.approx(d.mean()) and row["low"] == pytest.approx(low, abs=1e-9)
        assert row["high"] == pytest.approx(high, abs=1e-9) and "Holm over 2" in row["adjustment"]
        assert all(len(u["worlds"]) == 2 and u["worlds"][0] == 3000 + 10 * u["run_seed"] for u in row["per_world"])
    assert (tmp_path / "out" / "contest.png").stat().st_size > 0
    runs = sorted((tmp_path / "out" / "problems_switch_small.evaluation").glob("*.json"))
    assert len(runs) == 9
    stamps = {p: p.stat().st_mtime_ns for p in runs}
    assert _contest(tmp_path, policy).returncode == 0  # resumed: nothing rerun
    assert {p: p.stat().st_mtime_ns for p in runs} == stamps
    policy.write_text(POLICY + "\n# edited\n")  # an edited policy is a new run, the others are kept
    assert _contest(tmp_path, policy).returncode == 0
    rerun = [p.name for p in runs if p.stat().st_mtime_ns != stamps[p]]
    assert sorted(rerun) == [f"sign-sgd-test_lr=0.02__seed{k}.json" for k in range(3)]


def test_until_decided_uses_the_sequential_boundary(tmp_path):
    out = tmp_path / "seq"
    code = main(["contest", "problems_switch_small", "--learners", "adagrad", "--n-worlds", "3", "--until-decided",
                 "--max-worlds", "5", "--out", str(out), "--workers", "1"])
    assert code == 0
    record = json.loads((out / "contest.json").read_text())
    row = record["learners"]["adagrad"]
    assert record["sequential"] and record["max_worlds"] == 5
    assert row["n"] in (3, 4, 5) and (row["verdict"] != "undecided" or row["n"] == 5)
    assert "sequential" in row["adjustment"] and row["decision_high"] - row["decision_low"] > row["high"] - row["low"]


@pytest.mark.parametrize("arguments, message", [
    (["problems_switch_small", "--learners", "adagrad-rest"], "did you mean 'adagrad-reset'"),
    (["problems_switch_small", "--learners", "adagrad", "--import", "my_polcy"], "no module named 'my_polcy'"),
    (["problems_swich_small", "--learners", "adagrad"], "did you mean 'problems_switch_small'"),
    (["problems_switch_small", "--learners", "adagrad", "--worlds", "fixed"], "takes a range"),
    (["problems_switch_small", "--learners", "adagrad", "--until-decided"], "--max-worlds"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, arguments, message):
    assert main(["contest", *arguments, "--out", str(tmp_path / "bad")]) == 2
    error = capsys.readouterr().err
    assert message in error and error.count("\n") == 1
