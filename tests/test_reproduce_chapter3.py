"""`cqp-env reproduce --chapter 3`: the interval, the grid search, pooling, CQP's iterate trace and the energy
study held to independent computations, and a tiny end-to-end run checked against the JSON schema of
docs/design.md "Result files"."""
import json
import math

import numpy as np
import pytest
from scipy import stats

from cqp_env.cli import main
from cqp_env.crf import objective, random_problem, solve_relaxed
from cqp_env.core.metrics import confusion_matrix, scores, student_interval
from cqp_env.reproduce import chapter3, index
from cqp_env.reproduce.chapter3.energy import tiny_problems, tiny_study
from cqp_env.reproduce.chapter3.figures import cqp_trace
from cqp_env.reproduce.chapter3.grid import best_weight
from cqp_env.reproduce.chapter3.inference import TABLE_METHODS, pooled_confusion, theta_for
from cqp_env.reproduce.chapter3.summary import macro_row
from cqp_env.reproduce.chapter3.tables import paired_differences, verdict
from cqp_env.reproduce.chapter3.worlds import World, plda_problem


def test_student_interval_uses_the_tabulated_t_quantile():
    values = [1.0, 2.0, 3.0, 4.0, 5.0]  # s = √2.5; t(0.975, 4) = 2.776445 from printed tables
    mean, half = student_interval(values)
    assert mean == 3.0
    assert half == pytest.approx(2.776445 * math.sqrt(2.5) / math.sqrt(5), rel=1e-6)
    assert student_interval([0.3, 0.5])[1] == pytest.approx(12.706205 * math.sqrt(0.02) / math.sqrt(2), rel=1e-6)
    assert student_interval([0.7]) == (0.7, 0.0)


def test_grid_search_picks_the_argmax_of_the_mean_f1():
    rng = np.random.default_rng(0)
    weights = (2.0, 1.0, 0.5, 0.25, 0.125)
    for _ in range(20):
        table = {w: rng.random(4) for w in weights}
        brute = weights[int(np.argmax([table[w].mean() for w in weights]))]
        assert best_weight(table) == brute


def test_grid_search_ties_keep_unit_theta():
    assert best_weight({0.25: [0.5, 0.5], 1.0: [0.5, 0.5], 4.0: [0.5, 0.5]}) == 1.0
    assert best_weight({0.5: [0.6], 2.0: [0.6], 0.125: [0.1]}) == 2.0  # equally far from 1: the larger


def test_pooled_confusion_equals_the_confusion_of_all_frames_at_once():
    rng = np.random.default_rng(1)
    frames = [(rng.integers(0, 7, 50), rng.integers(0, 7, 50), rng.integers(1, 9, 50)) for _ in range(3)]
    records = [{"confusion": confusion_matrix(t, p, w).tolist()} for t, p, w in frames] + [{"confusion": None}]
    joined = confusion_matrix(*(np.concatenate([f[k] for f in frames]) for k in range(3)))
    np.testing.assert_allclose(pooled_confusion(records), joined)


def test_macro_row_averages_drives_per_seed_then_intervals_over_seeds():
    rng = np.random.default_rng(2)
    per_world = {(d, k): {"macro_precision": rng.random(), "macro_recall": rng.random(),
                          "macro_accuracy": rng.random(), "macro_f1": rng.random(), "macro_f1_thesis": rng.random(),
                          "accuracy": rng.random()} for d in "ab" for k in (0, 1, 2)}
    row = macro_row(per_world, [0, 1, 2], ["a", "b"])
    by_seed = [(per_world[("a", k)]["macro_f1"] + per_world[("b", k)]["macro_f1"]) / 2 for k in (0, 1, 2)]
    assert row["f1"] == pytest.approx(np.mean(by_seed))
    assert row["f1_interval"] == pytest.approx(4.302653 * np.std(by_seed, ddof=1) / math.sqrt(3), rel=1e-6)
    assert row["per_drive"]["a"]["f1"] == pytest.approx(np.mean([per_world[("a", k)]["macro_f1"] for k in (0, 1, 2)]))


def test_paired_differences_are_per_seed_differences():
    rows = {m: {"per_seed": {"f1": [0.5, 0.6, 0.7]}} for m in ("hop", "qp", "unary")}
    rows["cqp"] = {"per_seed": {"f1": [0.6, 0.8, 0.7]}}
    difference = paired_differences(rows)["cqp-hop"]
    assert difference["f1_difference"] == pytest.approx(0.1)
    assert difference["f1_difference_interval"] == pytest.approx(student_interval([0.1, 0.2, 0.0])[1])
    assert difference["verdict"] == "undecided" and difference["n"] == 3
    rows["cqp"] = {"per_seed": {"f1": [0.61, 0.72, 0.81]}}
    assert paired_differences(rows)["cqp-qp"]["verdict"] == "better"
    sentence = verdict(paired_differences(rows))
    assert sentence.startswith("CQP against HOP in F1 (+0.113 ± 0.") and "; mean ± 95 % CI (t), n = 3 worlds, paired): better;" in sentence


def test_cqp_trace_ends_where_the_solver_stops():
    problem = plda_problem(random_problem(300, seed=4))
    theta = theta_for(0.5)
    solved = solve_relaxed(problem, theta, pairwise="contrast")
    trace = cqp_trace(problem, theta, "contrast", solved.iterations)
    np.testing.assert_array_equal(trace.labels[-1], solved.labels)
    assert trace.relaxed[-1] == pytest.approx(solved.relaxed_objective, rel=1e-12)
    assert np.all(np.diff(trace.relaxed) >= -1e-9 * abs(trace.relaxed[-1]))  # Baum–Eagon: J never decreases
    assert trace.discrete[3] == objective(problem, theta, trace.labels[3], constrained=True, pairwise="contrast")


def test_energy_study_exact_map_bounds_every_labelling():
    problems = tiny_problems(4)
    study = tiny_study(problems, (1.0, 0.25))
    for entry in study.values():
        for row in entry["problems"]:
            for name in ("cqp", "map"):
                assert row[name]["objective"] <= row["exact"]["objective"] + 1e-9
        assert 0.0 <= entry["summary"]["map_is_exact"] <= 1.0


def test_world_seeds_follow_the_design_ranges():
    assert World("0093", "evaluation", 2).seed == 3020
    assert World("0048", "training", 4).seed == 1040
    with pytest.raises(ValueError, match="split"):
        World("0093", "calibration", 0)


def test_bad_run_seed_is_exit_2(tmp_path, capsys):
    assert main(["reproduce", "--chapter", "3", "--seeds", "200", "--out", str(tmp_path)]) == 2
    assert "run seed" in capsys.readouterr().err


TINY = chapter3.Chapter3Config(run_seeds=(0, 1), training_seeds=(4,), drives=("0093",), training_drives=("0048",),
                               length=1, every=1, training_every=1, grid=(1.0, 0.25), tiny_problems=2,
                               trace_iterations=3, figure_sizes=(50,), figure_repeats=1, general_budget=0.5)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    chapter3.reproduce(out / "chapter3", TINY, cache_dir=out / ".cache", progress=False, workers=1)
    return out


@pytest.fixture(scope="module")
def three_worlds(tiny_run):
    """TINY on a third evaluation world beside its two, the frames cache shared."""
    out = tiny_run / "three"
    chapter3.reproduce(out / "chapter3", TINY.with_run_seeds((0, 1, 2)), cache_dir=tiny_run / ".cache",
                       progress=False, workers=1)
    return out


def _world_f1(out, seed, method, weight=1.0):
    """Macro F1 of a world recomputed from its cached frame records (the frames' confusions pooled)."""
    saved = json.loads((out / "chapter3" / ".worlds" / "drive-0093" / f"world{3000 + 10 * seed}"
                        / f"weight_{weight:g}.json").read_text())
    confusion = sum(np.asarray(r["confusion"]) for r in saved["methods"][method]["frames"] if r["confusion"])
    return scores(confusion)["macro_f1"]


def _cqp_row(markdown):
    """The cells of the CQP row of the unit-Θ table of table_3_2.md."""
    return next(line for line in markdown.splitlines() if line.startswith("| CQP |")).split(" | ")[1:]


def t_cell(values, signed=False):
    """'mean ± half' from scipy's own t interval of the mean."""
    values = np.asarray(values, dtype=float)
    low, high = stats.t.interval(0.95, len(values) - 1, loc=values.mean(), scale=stats.sem(values))
    return f"{values.mean():{'+' if signed else ''}.3f} ± {(high - low) / 2:.3f}"


def test_two_worlds_print_both_values_and_three_the_t_interval(tiny_run, three_worlds):
    """The tables print the per-world values below three worlds and scipy's t interval from three on."""
    for out, seeds in ((tiny_run, (0, 1)), (three_worlds, (0, 1, 2))):
        cqp = [_world_f1(out, k, "cqp") for k in seeds]  # one drive: a world's score is its seed's value
        difference = [a - _world_f1(out, k, "unary") for a, k in zip(cqp, seeds)]
        if len(seeds) == 3:
            f1, gain, label = t_cell(cqp), t_cell(difference, signed=True), "mean ± 95 % CI (t), n = 3 worlds"
        else:
            f1, gain = ", ".join(f"{v:.3f}" for v in cqp), ", ".join(f"{v:+.3f}" for v in difference)
            label = "values, n = 2 worlds"
        table = (out / "chapter3" / "table_3_2.md").read_text()
        assert _cqp_row(table)[3] == f1  # F1 (macro): the thesis prints none beside it
        assert f"the unaries in F1 ({gain}; {label}, paired): " in table
        energy = (out / "chapter3" / "energy_domination.md").read_text()
        assert f"| methods | 1 | {f1} |" in energy and label in energy
        per_class = (out / "chapter3" / "table_3_3.md").read_text()
        assert label in per_class and (" ± " in per_class) == (len(seeds) == 3)


def test_tiny_run_writes_the_design_schema(tiny_run):
    table = json.loads((tiny_run / "chapter3" / "table_3_2.json").read_text())
    assert set(table["methods"]) == set(TABLE_METHODS) == set(table["searched"])
    for protocol in ("methods", "searched"):
        for row in table[protocol].values():
            for key in ("precision", "recall", "accuracy", "f1", "f1_interval", "f1_thesis", "pixel_accuracy"):
                assert isinstance(row[key], float) and row[key] >= 0.0
            assert row["f1"] <= 1.0
            assert row["f1_thesis"] == pytest.approx(2 * row["precision"] * row["recall"]
                                                     / (row["precision"] + row["recall"]), abs=0.05)
    for row in table["searched"].values():
        assert row["pairwise_weight"] in TINY.grid
    assert table["seeds"] == [0, 1] and table["world_seeds"] == [3000, 3010]
    assert table["methods"]["unary"]["calibration_anchor"] is True
    assert "pLDA" in table["unaries"]
    for name in ("table_3_2.md", "table_3_3.json", "table_3_3.md", "grid_search.json", "grid_search.png",
                 "energy_domination.json", "figure_3_9.png", "figure_3_10.png", "figure_3_9_3_10.json",
                 "figure_3_12/solver_times.png", "figure_3_12/solver_comparison.json"):
        assert (tiny_run / "chapter3" / name).is_file(), name


def test_tiny_run_resumes_from_its_world_files(tiny_run):
    files = sorted((tiny_run / "chapter3" / ".worlds").rglob("*.json"))
    before = {p: p.stat().st_mtime_ns for p in files}
    chapter3.reproduce(tiny_run / "chapter3", TINY, cache_dir=tiny_run / ".cache", progress=False, workers=1)
    assert {p: p.stat().st_mtime_ns for p in files} == before


def test_index_links_every_table_and_figure(tiny_run):
    page = index.write_index(tiny_run).read_text()
    assert "chapter3/table_3_2.json" in page and "chapter3/figure_3_9.png" in page
    assert ".worlds" not in page and ".cache" not in page
