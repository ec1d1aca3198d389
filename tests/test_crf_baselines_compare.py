"""The solver comparison (`cqp-env compare`): the general optimiser, the table,
saved results and resuming, on small problems."""
import json

import numpy as np
import pytest

from cqp_env.core.classes import N_CLASSES
from cqp_env.crf import objective, random_problem, solve
from cqp_env.crf import compare
from cqp_env.crf.general import reduced_value_and_gradient, solve_general
from cqp_env.crf.reduction import reduce_problem, reduced_objective


@pytest.mark.parametrize("pairwise", ("constant", "contrast"))
def test_reduced_gradient_matches_finite_differences(pairwise):
    problem = random_problem(40, seed=1)
    theta = np.random.default_rng(0).uniform(0.2, 2.0, 21)
    reduction = reduce_problem(problem, pairwise, constrained=True)
    mu = np.random.default_rng(1).dirichlet(np.ones(N_CLASSES), reduction.w)
    value, gradient = reduced_value_and_gradient(reduction, theta, mu)
    assert value == pytest.approx(reduced_objective(reduction, theta, mu))
    step = 1e-6
    for r, p in [(0, 0), (3, 2), (reduction.w - 1, 6)]:
        bumped = mu.copy()
        bumped[r, p] += step
        lowered = mu.copy()
        lowered[r, p] -= step
        numeric = (reduced_objective(reduction, theta, bumped) - reduced_objective(reduction, theta, lowered)) / (2 * step)
        assert gradient[r, p] == pytest.approx(numeric, rel=1e-5, abs=1e-6)


def test_general_optimiser_keeps_groups_and_nears_the_exact_optimum():
    ratios = []
    for seed in range(4):
        problem = random_problem(12, seed=seed, segment_size=12)
        theta = np.ones(21)
        solution = solve_general(problem, theta, "contrast")
        assert np.isfinite(objective(problem, theta, solution.labels, constrained=True, pairwise="contrast"))
        np.testing.assert_allclose(solution.mu.sum(1), 1.0)
        best = solve(problem, theta, "exact", pairwise="contrast", constrained=True).objective
        assert solution.objective <= best + 1e-9
        ratios.append(solution.objective / best)
    assert min(ratios) > 0.9, ratios


def test_general_optimiser_stops_at_its_time_limit():
    problem = compare.benchmark_problem(200)
    solution = solve_general(problem, np.ones(21), "contrast", time_limit=1e-3)
    assert not solution.converged
    with pytest.raises(ValueError, match="optimiser"):
        solve_general(problem, np.ones(21), optimiser="BOBYQA")


def test_groups_kept_counts_unsplit_segments():
    problem = compare.benchmark_problem(200, seed=2)
    assert problem.n_groups > 10
    labels = solve(problem, np.ones(21), "qp", pairwise="contrast").labels
    kept = [len(set(labels[problem.group == g])) == 1 for g in range(problem.n_groups)]
    assert 0 < np.mean(kept) < 1  # QP ignores the segments and splits some
    assert compare.groups_kept(problem, labels) == pytest.approx(np.mean(kept))


def test_comparison_table_curve_plot_and_resume(tmp_path, monkeypatch):
    lines = []
    results = compare.run_and_report(sizes=(30, 60), repeats=1, general_budget=5.0, out=tmp_path,
                                     table_size=60, progress=False, echo=lines.append, min_timed=0.0)
    text = "\n".join(lines)
    for method in (*compare.METHODS, compare.GENERAL):
        assert method in text
    assert "m = 60 superpixels" in text
    cqp = next(r for r in results if r.method == "cqp" and r.m == 60)
    assert cqp.objective == pytest.approx(solve(compare.benchmark_problem(60), np.ones(21), "cqp", pairwise="contrast").objective)
    assert cqp.groups_kept == 1.0 and len(cqp.seconds) >= 1
    saved = json.loads((tmp_path / "solver_comparison.json").read_text())
    assert len(saved["results"]) == len(results)
    assert (tmp_path / "solver_times.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    def no_measuring(*args, **kwargs):
        raise AssertionError("a saved measurement was measured again")

    monkeypatch.setattr(compare, "measure", no_measuring)
    again = compare.run_and_report(sizes=(30, 60), repeats=1, general_budget=5.0, out=tmp_path, resume=True,
                                   table_size=60, progress=False, echo=lambda line: None, min_timed=0.0)
    assert [(r.method, r.m, r.seconds) for r in again] == [(r.method, r.m, r.seconds) for r in results]


def test_comparison_rejects_bad_settings_and_files(tmp_path):
    with pytest.raises(ValueError, match="repeats"):
        compare.run_comparison(sizes=(30,), repeats=0, progress=False)
    with pytest.raises(ValueError, match="sizes"):
        compare.run_comparison(sizes=(), progress=False)
    broken = tmp_path / "solver_comparison.json"
    broken.write_text("{not json")
    with pytest.raises(ValueError, match="solver_comparison.json"):
        compare.load_results(broken, {})


def test_compare_command_is_wired():
    from cqp_env.cli import COMMANDS, build_parser
    from cqp_env.commands import compare as compare_command
    assert COMMANDS["compare"] is compare_command
    assert build_parser().parse_args(["compare", "--repeats", "1"]).repeats == 1
