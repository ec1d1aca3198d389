"""`cqp-env reproduce --chapter 4` on a tiny problem-level configuration: every file of docs/design.md
"Result files", the JSON schema, and the intervals, relative accuracy and regret recomputed independently from
the runs' own files."""
import builtins
import csv
import io
import json
import os
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy import stats

from cqp_env.oracle import OracleBudget
from cqp_env.reproduce import chapter4
from cqp_env.reproduce.index import write_index
from cqp_env.reproduce.chapter4.leaderboard import winner_sentence
from cqp_env.reproduce.chapter4.runs import cut_scenario
from cqp_env.runs.runner import learner_slug
from cqp_env.scenarios import SHIPPED_DIR, load_scenario

TINY = {"m": 60, "bias": 1.5, "B": 2, "iterations": None, "learners": ["frozen"], "seeds": [0]}
DRIVE = {**TINY, "name": "tiny_drive", "frames": (3,)}
SWITCH = {**TINY, "name": "tiny_switch", "frames": (3, 3), "recovery_frames": 3}
LOSSES = ("thesis", "thesis-per-step")
BOARD = ("frozen", "adagrad-reset", "sgd")
TUNED_SGD = "sgd:lr=0.05"  # the leaderboard's sgd under `thesis`, as if `cqp-env tune-learners` had chosen it


def _specs_file(root):
    """A learner-spec file: sgd tuned under `thesis`; an entry under `thesis-per-step` whose weights have changed
    since (a stale digest), which the leaderboard must ignore."""
    from cqp_env.crf.loss_file import resolve_loss

    path = root / "learners.yaml"
    path.write_text(yaml.safe_dump({"losses": {
        "thesis": {"digest": resolve_loss("thesis").digest, "learners": {"sgd": {"spec": TUNED_SGD}}},
        "thesis-per-step": {"digest": "0" * 16, "learners": {"sgd": {"spec": "sgd:lr=0.5"}}}}}))
    return str(path)


def _tiny_config(root, tiny_scenario, seeds=(0, 1), losses=LOSSES):
    """The tiny configuration: the shared tiny scenario as both drives, the switch and the leaderboard."""
    (root / "drive.yaml").write_text(yaml.safe_dump(tiny_scenario(**DRIVE), sort_keys=False))
    (root / "switch.yaml").write_text(yaml.safe_dump(tiny_scenario(**SWITCH), sort_keys=False))
    return chapter4.Chapter4Config(
        run_seeds=seeds, losses=losses, drives=(("0093", str(root / "drive.yaml")), ("0038", str(root / "drive.yaml"))),
        switch=str(root / "switch.yaml"), recovery_frames=3, b_values=(1, 2), leaderboard=(str(root / "switch.yaml"),),
        leaderboard_learners=BOARD, final_frames=2, specs_file=_specs_file(root),
        oracle_budget=OracleBudget(fit_frames=3, batch=2, steps=3, checkpoints=1, restarts=0))


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory, tiny_scenario):
    root = tmp_path_factory.mktemp("chapter4")
    config = _tiny_config(root, tiny_scenario)
    out = root / "out"
    records = (out / "chapter4" / ".runs" / ".scenarios").resolve()
    read_records = []
    open_ = io.open  # every file read goes through it (Path.read_text too)

    def counting_open(file, *args, **kwargs):
        mode = args[0] if args else kwargs.get("mode", "r")
        if isinstance(file, (str, os.PathLike)) and "r" in mode and records in Path(file).resolve().parents:
            read_records.append(Path(file).name)
        return open_(file, *args, **kwargs)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(builtins, "open", counting_open)
        patch.setattr(io, "open", counting_open)
        markdown = chapter4.reproduce(out / "chapter4", config, workers=1, progress=False)
    assert sorted(p.name for p in records.glob("*.yaml")) == ["tiny_drive.yaml", "tiny_switch.yaml"]
    assert read_records == [], "the cut scenarios travel to the runs: their records are never read back"
    write_index(out)
    return out, markdown


@pytest.fixture(scope="module")
def three_worlds(tmp_path_factory, tiny_scenario):
    """The tiny configuration on three worlds under one loss."""
    root = tmp_path_factory.mktemp("chapter4_three")
    out = root / "out"
    chapter4.reproduce(out / "chapter4", _tiny_config(root, tiny_scenario, (0, 1, 2), ("thesis",)), workers=1,
                       progress=False)
    return out


def _runs(out, scenario, learner, loss, seeds=(0, 1)):
    folder = out / "chapter4" / ".runs" / scenario
    summaries, frames = [], []
    for seed in seeds:
        stem = folder / f"{learner}__loss={loss}__seed{seed}"
        summaries.append(json.loads(stem.with_name(stem.name + ".json").read_text()))  # a spec's dots are no suffix
        with open(stem.with_name(stem.name + ".csv"), newline="") as handle:
            frames.append(list(csv.DictReader(handle)))
    return summaries, frames


def _t95(values):
    values = np.asarray(values, dtype=float)
    low, high = stats.t.interval(0.95, len(values) - 1, loc=values.mean(), scale=stats.sem(values))
    return values.mean(), (high - low) / 2


def _printed(values, signed=False, digits=3):
    """A cell as docs/design.md "Intervals" prints it, computed here: scipy's t interval from three values on,
    the values themselves below."""
    sign = "+" if signed else ""
    if len(values) < 3:
        return ", ".join(f"{v:{sign}.{digits}f}" for v in values)
    mean, half = _t95(values) if np.ptp(values) > 0 else (values[0], 0.0)  # scipy has no interval of a point
    return f"{mean:{sign}.{digits}f} ± {half:.{digits}f}"


def _row(markdown, start):
    """The cells of the Markdown table row that starts with `start`."""
    return next(line for line in markdown.splitlines() if line.startswith(start)).split(" | ")[len(start.split(" | ")):]


@pytest.mark.parametrize("worlds", [2, 3])
def test_tables_print_the_values_below_three_worlds_and_the_t_interval_from_three(reproduced, three_worlds, worlds):
    out = reproduced[0] if worlds == 2 else three_worlds
    seeds = tuple(range(worlds))
    label = "values, n = 2 worlds" if worlds == 2 else "mean ± 95 % CI (t), n = 3 worlds"
    fixed, _ = _runs(out, "tiny_drive", "frozen", "thesis", seeds)
    online, _ = _runs(out, "tiny_drive", "adagrad-reset", "thesis", seeds)
    table = (out / "chapter4" / "table_4_2.md").read_text()
    assert label in table
    cells = _row(table, "| 0093 | thesis | fixed Θ (CQP) |")
    assert cells[3] == _printed([s["macro_f1"] for s in fixed]) + " (0.846)"
    assert cells[4].rstrip(" |") == _printed([s["accuracy"] for s in fixed])
    gain = _row(table, "| 0093 | thesis | online − fixed (paired) |")
    verdict = json.loads((out / "chapter4" / "table_4_2.json").read_text())["drives"]["0093"]["losses"]["thesis"][
        "gain"]["f1"]["verdict"]
    assert gain[3] == (_printed([b["macro_f1"] - a["macro_f1"] for a, b in zip(fixed, online)], signed=True)
                       + f" {verdict} (+0.023)")
    assert "Paired cells (differences over the same worlds" in table and " decided" in table
    switch = {r: _runs(out, "tiny_switch", learner_slug(spec), "thesis", seeds)[0]
              for r, spec in chapter4.role_learners("thesis").items()}
    recovery = _row((out / "chapter4" / "figure_4_9.md").read_text(), "| thesis |")
    assert recovery[:3] == [_printed([s["recovery"] for s in switch[r]]) for r in ("fixed", "partial", "online")]
    assert label in (out / "chapter4" / "figure_4_9.md").read_text()
    board = (out / "leaderboard.md").read_text()
    assert f"every level {label}, unpaired" in board
    sgd = _runs(out, "tiny_switch", learner_slug(TUNED_SGD), "thesis", seeds)[0]
    assert _row(board, "| sgd |")[0] == _printed([s["recovery"] for s in sgd])


def test_layout_and_schema(reproduced):
    out, markdown = reproduced
    names = ["table_4_2", "table_4_3", "figure_4_2", "figure_4_6", "figure_4_8", "figure_4_9", "figure_4_10"]
    for name in names:
        for suffix in (".json", ".md"):
            assert (out / "chapter4" / f"{name}{suffix}").stat().st_size > 0
        if name.startswith("figure"):
            assert (out / "chapter4" / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
    table = json.loads((out / "chapter4" / "table_4_2.json").read_text())
    assert table["seeds"] == [0, 1] and table["loss_names"] == list(LOSSES)
    entry = table["drives"]["0093"]
    for loss in LOSSES:
        for role in ("fixed", "online"):
            assert {"precision", "recall", "accuracy", "f1", "f1_interval"} <= set(entry["losses"][loss][role])
    assert entry["thesis"]["f1"] == {"fixed": 0.8458, "online": 0.8692, "gain": pytest.approx(0.0234)}
    assert {"oracle_accuracy", "oracle_macro_f1", "headroom"} <= set(entry["oracle"])
    # the oracle saw the runs' worlds: its Θ = 1 scores exactly what the frozen runs recorded
    assert entry["oracle"]["frozen_accuracy"] == pytest.approx(entry["losses"]["thesis"]["fixed"]["pixel_accuracy"])
    assert "agreement" in table and table["agreement"].startswith("The thesis's online CQP gained +2.3 to +5.3")
    per_class = json.loads((out / "chapter4" / "table_4_3.json").read_text())
    assert set(per_class["classes"]) == {"pedestrian_cyclist", "ground", "vegetation", "building", "sky", "vehicle"}
    b = json.loads((out / "chapter4" / "figure_4_10.json").read_text())
    assert set(b["losses"]["thesis"]["B"]) == {"1", "2"}
    board = json.loads((out / "leaderboard.json").read_text())
    assert set(board["scenarios"]["tiny_switch"]["losses"]["thesis"]) == set(BOARD)
    assert board["leaderboard_specs"] == {"thesis": {"frozen": "frozen", "adagrad-reset": "adagrad-reset",
                                                     "sgd": TUNED_SGD},
                                          "thesis-per-step": {name: name for name in BOARD}}
    text = (out / "leaderboard.md").read_text()
    assert f"chose with one budget for all: `{TUNED_SGD}`" in text and "none was tuned under it" in text
    index = (out / "index.html").read_text()
    assert "chapter4/table_4_2.md" in index and "chapter4/figure_4_9.png" in index and "leaderboard.md" in index
    assert ".runs" not in index
    assert "## Figure 4.10" in markdown and "## Leaderboard" in markdown


def test_intervals_match_an_independent_t_interval(reproduced):
    out, _ = reproduced
    table = json.loads((out / "chapter4" / "table_4_2.json").read_text())
    for loss in LOSSES:
        fixed, _ = _runs(out, "tiny_drive", "frozen", loss)
        online, _ = _runs(out, "tiny_drive", "adagrad-reset", loss)
        row = table["drives"]["0093"]["losses"][loss]
        mean, half = _t95([s["macro_f1"] for s in fixed])
        assert row["fixed"]["f1"] == pytest.approx(mean) and row["fixed"]["f1_interval"] == pytest.approx(half)
        differences = [b["macro_precision"] - a["macro_precision"] for a, b in zip(fixed, online)]
        if np.ptp(differences) > 0:
            mean, half = _t95(differences)
            assert row["gain"]["precision"]["interval"] == pytest.approx(half)
        assert row["gain"]["precision"]["difference"] == pytest.approx(np.mean(differences))


def test_relative_accuracy_and_regret_recomputed(reproduced):
    out, _ = reproduced
    figure = json.loads((out / "chapter4" / "figure_4_6.json").read_text())
    board = json.loads((out / "leaderboard.json").read_text())
    for loss in LOSSES:
        _, fixed = _runs(out, "tiny_drive", "frozen", loss)
        _, online = _runs(out, "tiny_drive", "adagrad-reset", loss)
        gains = np.array([[float(b["accuracy"]) - float(a["accuracy"]) for a, b in zip(f, o)]
                          for f, o in zip(fixed, online)])
        series = figure["drives"]["0093"][loss]
        assert series["mean"] == pytest.approx(gains.mean(axis=0).tolist())
        assert series["mean_gain"] == pytest.approx(gains.mean())
        assert series["positive_share"] == pytest.approx(float(np.mean(gains > 0)))
        _, runs = _runs(out, "tiny_switch", learner_slug(TUNED_SGD) if loss == "thesis" else "sgd", loss)
        regrets = []
        for seed, frames in enumerate(runs):
            oracle = json.loads((out / "chapter4" / ".runs" / "tiny_switch" / f"oracle__loss=thesis__seed{seed}.json")
                                .read_text())
            per_frame = [a for s in oracle["segments"] for a in s["frame_accuracy"]["oracle"]]
            regrets.append(sum(per_frame[int(r["frame"])] - float(r["accuracy"]) for r in frames))
        assert board["scenarios"]["tiny_switch"]["losses"][loss]["sgd"]["regret"] == pytest.approx(np.mean(regrets))


def test_leaderboard_pairs_every_learner_with_frozen_by_run_key(reproduced):
    out, _ = reproduced
    board = json.loads((out / "leaderboard.json").read_text())["scenarios"]["tiny_switch"]
    frozen, _ = _runs(out, "tiny_switch", "frozen", "thesis")
    sgd, _ = _runs(out, "tiny_switch", learner_slug(TUNED_SGD), "thesis")
    entry = board["losses"]["thesis"]["sgd"]["recovery_vs_frozen"]
    assert entry["per_seed"] == pytest.approx([b["recovery"] - a["recovery"] for a, b in zip(frozen, sgd)])
    assert entry["run_seeds"] == [0, 1] and entry["verdict"] in ("better", "worse", "equivalent", "undecided")
    assert "Holm over 2" in entry["adjustment"] and "recovery_vs_frozen" not in board["losses"]["thesis"]["frozen"]
    assert board["decided"]["thesis"].endswith(tuple(["decided"] + [f"{v})" for v in ("better", "worse", "equivalent")]))
    assert "against the frozen Θ (recovery, paired by world" in board["verdict"]["thesis"]
    text = (out / "leaderboard.md").read_text()
    assert "Δ recovery vs frozen (paired) (thesis)" in text and "| baseline |" in text
    assert f"{entry['verdict']} |" in _row(text, "| sgd |")[3] + " |"


def test_paired_differences_follow_run_keys_not_positions(reproduced):
    from cqp_env.reproduce.chapter4.items import paired

    out, _ = reproduced
    summaries = {name: _runs(out, "tiny_drive", name, "thesis")[0] for name in ("frozen", "adagrad-reset")}
    runs = {name: [(s, None) for s in found] for name, found in summaries.items()}
    forward = paired(runs["frozen"], runs["adagrad-reset"], "accuracy")
    shuffled = paired(runs["frozen"][::-1], runs["adagrad-reset"], "accuracy")
    assert shuffled["per_seed"] == forward["per_seed"] and forward["run_seeds"] == [0, 1]
    left = paired(runs["frozen"][:1], runs["adagrad-reset"], "accuracy")
    assert left["n"] == 1 and left["left_out"] == "1 run of the learner without a partner left out"


def test_winner_sentence_names_the_winner_margin_and_headroom():
    sentence = winner_sentence({"frozen": 0.80, "adagrad": 0.83, "sgd": 0.70}, 0.06)
    assert sentence.startswith("adagrad recovered best (0.830")
    assert "3.0 points ahead of frozen" in sentence and "6.0 points above the frozen Θ" in sentence
    assert "took 50% of that headroom." in sentence
    assert "took 150% of that headroom (more than all" in winner_sentence({"frozen": 0.80, "adagrad": 0.83}, 0.02)
    assert "headroom is unknown" in winner_sentence({"frozen": 0.8, "sgd": 0.7}, None)
    third = winner_sentence({"frozen": 0.80, "adagrad": 0.83, "sgd": 0.82}, 0.06)
    assert "1.0 points ahead of sgd, +3.0 against the frozen Θ" in third
    assert "tied with sgd" in winner_sentence({"frozen": 0.80, "adagrad": 0.83, "sgd": 0.83}, 0.06)


def test_a_loss_file_tuned_with_adagrad_reset_runs_online_and_partial_cqp_with_that_spec(tmp_path):
    from cqp_env.crf.loss import LossWeights
    from cqp_env.crf.loss_file import weights_mapping

    path = tmp_path / "loss.yaml"
    spec = "adagrad-reset:lr=0.05,delta=0.01,v=3"
    path.write_text(yaml.safe_dump({**weights_mapping(LossWeights()), "provenance": {"learner": spec}}))
    assert chapter4.role_learners(str(path)) == {"fixed": "frozen", "online": spec,
                                                  "partial": "partial:inner=adagrad-reset,lr=0.05,delta=0.01,v=3"}
    assert chapter4.role_learners("thesis") == chapter4.LEARNERS
    tuned = "adagrad-reset:lr=0.02,delta=0.001,v=5"
    assert chapter4.role_learners(str(path), {"adagrad-reset": tuned, "sgd": "sgd:lr=1"}) == {
        "fixed": "frozen", "online": tuned, "partial": "partial:inner=adagrad-reset,lr=0.02,delta=0.001,v=5"}


def test_a_cut_scenario_is_the_scenario_its_record_reads_as(tmp_path):
    """The cut Scenario that travels to the runs equals what its YAML record would give if it were read."""
    for name, frames, recovery in (("problems_gradual_small", 4, 3), ("drive_0093_to_0071", 6, 50), ("drive_0093", None, 50)):
        cut = cut_scenario(SHIPPED_DIR / f"{name}.yaml", tmp_path, frames, recovery)
        read = load_scenario(cut.path)
        assert cut.path == tmp_path / f"{read.name}.yaml"
        assert cut == read and cut.document == read.document and cut.loss == read.loss
        assert cut.worlds == "evaluation" and cut.recovery_frames == min(recovery, *(s.frames for s in cut.segments))
        if frames is not None:
            assert all(s.frames <= frames for s in cut.segments)
        assert all(s.blend <= max(1, s.frames // 2) for s in cut.segments)
    assert any(s.blend for s in cut_scenario(SHIPPED_DIR / "problems_gradual_small.yaml", tmp_path, 4).segments)


def test_frames_cut_every_segment_and_bound_the_window():
    config = chapter4.QUICK.with_frames(12)
    assert (config.drive_frames, config.switch_frames, config.recovery_frames) == (12, 12, 12)
    assert chapter4.FULL.with_frames(80).recovery_frames == 50
    with pytest.raises(ValueError, match="frames must be an integer ≥ 2, got 1"):
        chapter4.QUICK.with_frames(1)


@pytest.mark.parametrize("option", [["--frames", "1"], ["--losses", "no-such-loss.yaml"]])
def test_a_bad_chapter_4_option_stops_reproduce_before_any_work(tmp_path, capsys, option):
    from cqp_env import cli

    assert cli.main(["reproduce", *option, "--out", str(tmp_path / "out")]) == 2
    assert "cqp-env reproduce:" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_the_command_line_sets_frames_and_the_oracle_budget_of_either_configuration():
    from cqp_env.cli import build_parser
    from cqp_env.commands.reproduce import _chapter4_config

    args = build_parser().parse_args(["reproduce", "--chapter", "4", "--frames", "20", "--oracle-budget", "quick"])
    config = _chapter4_config(args, chapter4)
    assert config.oracle_budget == chapter4.QUICK.oracle_budget and config.b_values == chapter4.FULL.b_values
    assert config.leaderboard == chapter4.FULL.leaderboard and config.drive_frames == 20
    quick = _chapter4_config(build_parser().parse_args(["reproduce", "--quick", "--oracle-budget", "full"]), chapter4)
    assert quick.oracle_budget == chapter4.FULL.oracle_budget and quick.run_seeds == (0, 1)
