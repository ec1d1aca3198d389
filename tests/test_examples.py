"""The examples run end to end in a tiny configuration and write what their docstrings promise."""
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ppo_learning_rate_example_trains_scores_and_rescores_a_saved_policy(tmp_path):
    script = str(ROOT / "examples" / "ppo_learning_rate.py")
    tiny = ["--timesteps", "256", "--worlds", "1", "--training-worlds", "1", "--frames", "10", "--out", str(tmp_path)]
    done = subprocess.run([sys.executable, script, *tiny], cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    record = json.loads((tmp_path / "ppo_learning_rate.json").read_text())
    assert set(record["recovery"]) == {"ppo-scaled adagrad", "adagrad", "frozen"}
    assert all(0.0 <= entry["mean"] <= 1.0 for entry in record["recovery"].values())
    assert -3.0 <= record["actions"]["mean"] <= 1.0 and (tmp_path / "ppo_learning_rate.png").stat().st_size > 5000
    assert record["training"]["timesteps_trained"] >= 256 and "ppo_policy.zip" in done.stdout
    assert "values, n = 1 worlds" in done.stdout  # one world: the value itself, labelled
    (tmp_path / "ppo_policy.zip").rename(tmp_path / "saved.zip")
    other = ["--timesteps", "99", "--worlds", "1", "--frames", "10", "--out", str(tmp_path)]  # not what it trained with
    again = subprocess.run([sys.executable, script, *other, "--policy", str(tmp_path / "saved.zip")],
                           cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert again.returncode == 0, again.stderr[-3000:]
    rescored = json.loads((tmp_path / "ppo_learning_rate.json").read_text())
    assert rescored["recovery"] == record["recovery"] and not (tmp_path / "ppo_policy.zip").exists()
    assert "ppo_policy.zip" not in again.stdout  # nothing trained, nothing saved, nothing claimed
    assert rescored["training"] == {**record["training"], "policy": str(tmp_path / "saved.zip")}
