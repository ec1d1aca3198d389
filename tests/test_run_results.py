"""Run results are keyed by what changes them, corrupt ones are set aside and redone, and an interrupted
sweep stops its workers, keeps what finished and exits 130."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cqp_env.runs.runner import run_one

ROOT = Path(__file__).resolve().parents[1]
KEYED = {"name": "keyed", "learners": ["frozen", "adagrad"], "seeds": [0]}


def test_a_rerun_reuses_a_result_only_while_nothing_that_changes_it_has_changed(tmp_path, capsys, tiny_scenario_file):
    out = tmp_path / "out"
    scenario = tiny_scenario_file(**KEYED, frames=(3, 3), iterations=10)
    first = run_one(scenario, "adagrad", 0, out, progress=False)
    result = out / "keyed" / "adagrad__seed0.json"
    stamp = result.stat().st_mtime_ns
    assert run_one(scenario, "adagrad", 0, out, progress=False) == first and result.stat().st_mtime_ns == stamp

    tiny_scenario_file(**KEYED, frames=(3, 3), iterations=11)  # same name, learner and seed; other content
    second = run_one(scenario, "adagrad", 0, out, progress=False)
    assert second["key"] != first["key"] and second["env_options"]["iterations"] == 11
    kept = out / "keyed" / "superseded" / first["key"] / "adagrad__seed0.json"
    assert json.loads(kept.read_text()) == first and kept.with_suffix(".csv").is_file()
    assert "result of another setting" in capsys.readouterr().err

    changed_learner = run_one(scenario, "adagrad:lr=0.05", 0, out, progress=False)
    assert changed_learner["key"] != second["key"]
    overridden = run_one(scenario, "adagrad", 0, out, {"B": 3}, progress=False)
    assert overridden["key"] != second["key"]


def test_the_key_covers_the_learners_defaults_and_the_world_content(tmp_path, tiny_scenario_file):
    from cqp_env.online.env import SegmentationStream
    from cqp_env.online.run_key import run_key

    import learners

    env = SegmentationStream(tiny_scenario_file(**KEYED, frames=(3, 3), iterations=10))
    same = run_key(env, learners.make("adagrad"), 0)["digest"]
    assert run_key(env, learners.make("adagrad", lr=0.037), 0)["digest"] == same  # the default, spelt out
    assert run_key(env, learners.make("adagrad", lr=0.05), 0)["digest"] != same
    assert run_key(env, learners.make("adagrad"), 1)["digest"] != same


def test_profile_file_edits_change_the_key_of_a_simulated_segment(tmp_path):
    from cqp_env.online.env import SegmentationStream
    from cqp_env.online.run_key import run_key

    import learners

    profile = tmp_path / "world.yaml"
    profile.write_text("extends: urban-traffic\n")
    scenario = tmp_path / "world_scenario.yaml"
    scenario.write_text("name: w\nsegments:\n  - {name: a, source: 'synthetic:world.yaml', frames: 2, seed: 5}\n"
                        "learners: [frozen]\n")
    before = run_key(SegmentationStream(scenario), learners.make("frozen"), 0)
    profile.write_text("extends: urban-traffic\npeople: {pedestrians_per_100m: [20, 30]}\n")
    after = run_key(SegmentationStream(scenario), learners.make("frozen"), 0)
    assert before["digest"] != after["digest"]
    assert "perception" in after["fields"]  # models and settings are in the key of frame segments


def test_a_new_world_version_changes_the_key_and_the_identity_of_a_simulated_segment(tmp_path, monkeypatch):
    """Frames rendered by another version of the world's code are other frames, though the profile is the same."""
    from cqp_env.online.env import SegmentationStream
    from cqp_env.online.run_key import run_key
    from cqp_env.sources import synthetic
    from cqp_env.sources.spec import open_source

    import learners

    scenario = tmp_path / "world_scenario.yaml"
    scenario.write_text("name: w\nsegments:\n  - {name: a, source: 'synthetic:urban-traffic', frames: 2, seed: 5}\n"
                        "learners: [frozen]\n")
    spec = "synthetic:urban-traffic?frames=2&seed=5"
    before = run_key(SegmentationStream(scenario), learners.make("frozen"), 0)["digest"], open_source(spec).identity
    monkeypatch.setattr(synthetic, "WORLD_VERSION", synthetic.WORLD_VERSION + 1)
    after = run_key(SegmentationStream(scenario), learners.make("frozen"), 0)["digest"], open_source(spec).identity
    assert before[0] != after[0] and before[1] != after[1]
    assert after[1].endswith(f"#world={synthetic.WORLD_VERSION}")


@pytest.mark.parametrize("damage", [b'{"accuracy": 0.5, "frames"', b"", b"[1, 2]"])
def test_a_corrupt_result_is_named_set_aside_and_redone(tmp_path, capsys, damage, tiny_scenario_file):
    out = tmp_path / "out"
    scenario = tiny_scenario_file(**KEYED, frames=(3, 3), iterations=10)
    first = run_one(scenario, "frozen", 0, out, progress=False)
    result = out / "keyed" / "frozen__seed0.json"
    result.write_bytes(damage)
    again = run_one(scenario, "frozen", 0, out, progress=False)
    assert again["accuracy"] == first["accuracy"] and json.loads(result.read_text())["key"] == first["key"]
    assert (out / "keyed" / "corrupt" / "frozen__seed0.json").read_bytes() == damage
    error = capsys.readouterr().err
    assert str(result) in error and "unreadable result" in error and "redone" in error


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_to_the_main_process_stops_the_sweep_keeps_finished_runs_and_exits_130(tmp_path, signum, tiny_scenario_file):
    scenario = tiny_scenario_file(**KEYED, frames=(40, 40), iterations=25)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "cqp_env.cli", "sweep", str(scenario), "--out", str(out), "--workers", "2",
               "--learners", "frozen", "adagrad", "adagrad-reset", "adadelta", "--seeds", "0", "1"]
    process = subprocess.Popen(command, cwd=ROOT, start_new_session=True, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    folder = out / "keyed"
    deadline = time.monotonic() + 300
    while not list(folder.glob("*.json")) and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.05)
    assert process.poll() is None, "the sweep ended before it could be interrupted"
    finished = {p.name: p.read_bytes() for p in folder.glob("*.json")}
    sent = time.monotonic()
    process.send_signal(signum)  # the main process only, as `kill` does
    try:
        _, stderr = process.communicate(timeout=60)
    finally:
        os.killpg(process.pid, signal.SIGKILL) if process.poll() is None else None
    assert process.returncode == 130, stderr
    assert time.monotonic() - sent < 30
    assert "interrupted — rerun the same command to resume" in stderr and "Traceback" not in stderr
    for name, content in finished.items():
        assert (folder / name).read_bytes() == content
    assert len(list(folder.glob("*.json"))) < 8  # it stopped, it did not finish the sweep
    deadline = time.monotonic() + 20  # no worker outlives it (the fork server and resource tracker follow)
    while _group_alive(process.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _group_alive(process.pid)


def _group_alive(group: int) -> bool:
    try:
        os.killpg(group, 0)
    except ProcessLookupError:
        return False
    return True
