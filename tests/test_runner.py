"""Runs, sweeps (process pool and Ray) and reports: atomic resumable results, identical across backends."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import scipy.stats

from cqp_env.perception.pipeline import model_sets
from cqp_env.runs.report import write_report
from cqp_env.runs.runner import TIMING_COLUMNS, read_csv, run_one, sweep, sweep_tasks

ROOT = Path(__file__).resolve().parents[1]
RUNS = {"m": 80, "learners": ["frozen", "adagrad", "adagrad-reset"], "seeds": [0, 1], "recovery_frames": 3}
SUMMARY_TIMINGS = ("seconds", "steps_per_second", "segment_time", "grad_time")


def results(out):
    """{run file stem: (summary without timings, per-frame columns without timings)} of a results folder."""
    found = {}
    for path in sorted(Path(out).glob("*/*.json")):
        summary = {k: v for k, v in json.loads(path.read_text()).items() if k not in SUMMARY_TIMINGS}
        frames = {k: v for k, v in read_csv(path.with_suffix(".csv")).items() if k not in TIMING_COLUMNS}
        found[f"{path.parent.name}/{path.stem}"] = (summary, frames)
    return found


def assert_same_results(a, b):
    assert a.keys() == b.keys() and a
    for key in a:
        (sa, fa), (sb, fb) = a[key], b[key]
        assert json.dumps(sa, sort_keys=True) == json.dumps(sb, sort_keys=True), key
        assert fa.keys() == fb.keys()
        for column in fa:
            np.testing.assert_array_equal(fa[column], fb[column], err_msg=f"{key}: {column}")


def test_run_writes_csv_and_summary_and_is_not_redone(tmp_path, tiny_scenario_file):
    scenario = tiny_scenario_file(**RUNS, frames=(4, 4))
    summary = run_one(scenario, "adagrad", 0, tmp_path / "out", progress=False)
    json_path = tmp_path / "out" / "tiny" / "adagrad__seed0.json"
    frames = read_csv(json_path.with_suffix(".csv"))
    assert list(frames["frame"]) == list(range(8)) and summary["frames"] == 8
    assert summary["switch_frames"] == [4]
    late = (frames["frame"] >= 4) & (frames["frame"] < 7)
    assert summary["recovery"] == pytest.approx(frames["accuracy"][late].mean())
    assert summary["accuracy"] == pytest.approx(np.nanmean(frames["accuracy"]))
    assert not np.allclose(frames["theta_0"], 1.0)  # Θ moved and was recorded per frame
    stamp = json_path.stat().st_mtime_ns
    again = run_one(scenario, "adagrad", 0, tmp_path / "out", progress=False)
    assert json_path.stat().st_mtime_ns == stamp and again == json.loads(json_path.read_text())
    assert not list((tmp_path / "out").rglob("*.tmp"))


def test_killed_sweep_resumes_without_redoing_or_losing_runs(tmp_path, tiny_scenario_file):
    scenario = tiny_scenario_file(**RUNS, frames=(5, 5))
    command = [sys.executable, "-m", "cqp_env.cli", "sweep", str(scenario), "--out", str(tmp_path / "killed"),
               "--workers", "1"]
    process = subprocess.Popen(command, cwd=ROOT, start_new_session=True, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
    summaries = tmp_path / "killed" / "tiny"
    deadline = time.monotonic() + 120
    while not list(summaries.glob("*.json")) and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.02)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    finished = {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in summaries.glob("*.json")}
    assert 1 <= len(finished) < 6, f"expected the sweep killed midway, found {len(finished)} finished runs"

    subprocess.run(command, cwd=ROOT, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    for name, (stamp, content) in finished.items():  # finished runs were kept, not redone
        assert (summaries / name).stat().st_mtime_ns == stamp and (summaries / name).read_bytes() == content
    sweep(sweep_tasks([scenario], None, None, tmp_path / "clean"), workers=1, progress=False)
    assert_same_results(results(tmp_path / "killed"), results(tmp_path / "clean"))


def test_report_table_and_plots(tmp_path, tiny_scenario_file):
    scenario = tiny_scenario_file(**RUNS, frames=(4, 4))
    for learner in ("frozen", "adagrad"):
        for seed in (0, 1):
            run_one(scenario, learner, seed, tmp_path / "out", progress=False)
    text = write_report(tmp_path / "out")
    assert "| frozen | 2 |" in text and "| adagrad | 2 |" in text and "recovery" in text
    folder = tmp_path / "out" / "tiny"
    for name in ("accuracy.png", "recovery.png", "theta_adagrad.png"):
        assert (folder / name).stat().st_size > 10000, name
        assert f"]({name})" in (folder / "report.md").read_text()
    assert not (folder / "theta_frozen.png").exists()  # a frozen Θ has nothing to plot
    frozen = [json.loads((folder / f"frozen__seed{s}.json").read_text())["accuracy"] for s in (0, 1)]
    row = text.split("| frozen |")[1].split("\n")[0]  # below three seeds: the values themselves
    assert ", ".join(f"{v:.4f}" for v in frozen) in row and "±" not in row
    assert "## tiny (values, n = 2 seeds)" in text


def test_report_pairs_each_learner_with_frozen_by_run_key(tmp_path, tiny_scenario_file):
    scenario = tiny_scenario_file(**RUNS, frames=(4, 4))
    for learner, seeds in (("frozen", (0, 1)), ("adagrad", (1,))):
        for seed in seeds:
            run_one(scenario, learner, seed, tmp_path / "out", progress=False)
    text = write_report(tmp_path / "out")
    folder = tmp_path / "out" / "tiny"
    summary = lambda name: json.loads((folder / f"{name}__seed1.json").read_text())
    gain = summary("adagrad")["recovery"] - summary("frozen")["recovery"]
    assert "| Δ vs frozen (paired) |" in text and "| baseline |" in text
    assert f"| {gain:+.4f} undecided |" in text.split("| adagrad |")[1].split("\n")[0]
    assert "adagrad: 1 run of the baseline without a partner left out" in text
    assert "learner − frozen recovery on the same worlds" in text

    alone = tmp_path / "alone"
    run_one(scenario, "adagrad", 0, alone, progress=False)
    text = write_report(alone)
    assert "Δ vs frozen" not in text.split("\n- ")[0] and "no frozen run here" in text


def test_a_single_seed_table_has_no_interval(tmp_path, tiny_scenario_file):
    scenario = tiny_scenario_file(**RUNS, frames=(4, 4))
    summary = run_one(scenario, "frozen", 0, tmp_path / "out", progress=False)
    text = write_report(tmp_path / "out")
    row = text.split("| frozen |")[1].split("\n")[0]
    assert "±" not in row and f"{summary['accuracy']:.4f}" in row and "## tiny (values, n = 1 seeds)" in text


def test_a_learner_keeps_its_colour_whatever_else_is_plotted():
    from cqp_env.runs.report import learner_colours

    alone = learner_colours(["adagrad"])
    crowded = learner_colours(["frozen", "partial", "sgd", "adagrad", "adagrad:lr=0.1 [B=3]"])
    assert alone["adagrad"] == crowded["adagrad"] and crowded["frozen"] != crowded["adagrad"]
    assert len({crowded[k] for k in ("frozen", "partial", "adagrad")}) == 3
    assert learner_colours(["adagrad:lr=0.1 [B=3]"]) == {"adagrad:lr=0.1 [B=3]": crowded["adagrad:lr=0.1 [B=3]"]}


def test_every_shipped_learner_has_its_own_colour_under_its_tuned_label_and_overrides():
    import learners
    from cqp_env.runs.report import learner_colours

    # the shipped ones: a test of a user policy in the same process may have registered another
    names = sorted(n for n in learners.available() if learners.source_digest(learners.make(n)) is None)
    assert len(names) == 11
    plain = learner_colours(names)
    labelled = learner_colours([f"{name} (tuned) [loss=tuned]" for name in names])
    assert len(set(plain.values())) == len(names)
    assert [plain[name] for name in names] == [labelled[f"{name} (tuned) [loss=tuned]"] for name in names]


def test_cli_run_and_report(tmp_path, tiny_scenario_file):
    scenario = tiny_scenario_file(**RUNS, frames=(3, 3))
    out = tmp_path / "cli"
    done = subprocess.run([sys.executable, "-m", "cqp_env.cli", "run", str(scenario), "--learner", "adagrad:lr=0.05",
                           "--seed", "3", "--out", str(out), "--set", "B=3"], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "adagrad:lr=0.05" in done.stdout
    summary = json.loads((out / "tiny" / "adagrad_lr=0.05__B=3__seed3.json").read_text())
    assert summary["env_options"]["B"] == 3 and summary["seed"] == 3
    shown = subprocess.run([sys.executable, "-m", "cqp_env.cli", "report", str(out)], cwd=ROOT, capture_output=True,
                           text=True)
    assert shown.returncode == 0 and "| adagrad (custom) [B=3] | 1 |" in shown.stdout  # a short label,
    assert "adagrad (custom) = `adagrad:lr=0.05`" in shown.stdout                       # the spec beside it


@pytest.mark.parametrize("argv, hint", [
    (["run", "--learner", "adagrd"], "did you mean 'adagrad'?"),
    (["run", "--learner", "adagrad:lrr=0.1"], "did you mean 'lr'?"),
    (["sweep", "--learners", "frozen", "adagrd"], "did you mean 'adagrad'?"),
])
def test_bad_learner_specs_are_one_message_with_exit_2_before_any_run(tmp_path, capsys, argv, hint):
    from cqp_env import cli

    scenario = str(Path(__file__).resolve().parents[1] / "scenarios" / "problems_switch_small.yaml")
    command, *options = argv
    assert cli.main([command, scenario, *options, "--out", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err
    assert hint in error and "Traceback" not in error and len(error.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()  # nothing ran, not even the valid `frozen`


def test_a_run_command_reads_each_yaml_file_once_and_never_reads_its_records(tmp_path, monkeypatch):
    """`cqp-env run` of two learners over two seeds: the scenario, its loss file and its profile are each read and
    parsed once; the run records under OUT/.scenarios/ are written, never read back."""
    import builtins
    import io

    import yaml

    from cqp_env.cli import main
    from cqp_env.crf import LossWeights
    from cqp_env.crf.loss_file import write_loss_file

    write_loss_file(tmp_path / "loss.yaml", LossWeights(reg=0.4), {"source": "this test"})
    (tmp_path / "dusk.yaml").write_text("extends: residential\n")
    scenario = tmp_path / "read_once.yaml"
    scenario.write_text("""\
name: read_once
segments:
  - {name: street, source: "synthetic:dusk.yaml?resolution=0.17", frames: 2}
  - {name: drift, problems: {m: 40, bias: [0, 0, 0, 1.0, 0, 0, 0]}, frames: 2}
env: {B: 1, iterations: 8, loss: loss.yaml}
worlds: training
""")
    reads, parses = [], []
    open_ = io.open  # every file read goes through it (Path.read_text too)

    def recorded(path):
        if str(path).endswith((".yaml", ".yml")):
            reads.append(Path(path).resolve())

    def counting_open(file, *args, **kwargs):
        if isinstance(file, (str, os.PathLike)):
            recorded(file)
        return open_(file, *args, **kwargs)

    reader_init = yaml.reader.Reader.__init__

    def counting_reader(self, stream):
        parses.append(stream)
        reader_init(self, stream)

    monkeypatch.setattr(builtins, "open", counting_open)
    monkeypatch.setattr(io, "open", counting_open)
    monkeypatch.setattr(yaml.reader.Reader, "__init__", counting_reader)
    model_sets.cache_clear()  # another test in this process may have read the shipped model sets already
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--learner", "frozen", "--learner", "adagrad", "--seed", "0", "--seed", "1",
                 "--out", str(out)]) == 0
    assert len(list((out / "read_once").glob("*.json"))) == 4
    records = sorted((out / ".scenarios").glob("*.yaml"))
    assert [p.name for p in records] == ["read_once__seed0.yaml", "read_once__seed1.yaml"]
    assert not [p for p in reads if (out / ".scenarios").resolve() in p.parents]
    counts = {p: reads.count(p) for p in set(reads)}
    profile = Path(__file__).resolve().parents[1] / "cqp_env" / "sources" / "synthetic" / "profiles" / "residential.yaml"
    model_sets_file = Path(__file__).resolve().parents[1] / "cqp_env" / "perception" / "models" / "model_sets.yaml"
    assert set(counts) == {scenario.resolve(), (tmp_path / "loss.yaml").resolve(), (tmp_path / "dusk.yaml").resolve(),
                           profile.resolve(), model_sets_file.resolve()}
    assert set(counts.values()) == {1}, counts
    assert len(parses) == len(counts)
