"""One interval convention (docs/design.md "Intervals"): mean ± the 95 % Student-t half-width over n values,
labelled "mean ± 95 % CI (t), n = N", the values themselves below three, a standard deviation only labelled.
The numbers are held to scipy.stats.t.interval, computed here independently of the formatter."""
import numpy as np
import pytest
import scipy.stats

from cqp_env.core.metrics import format_interval, format_sd, interval_label, labelled_interval
from cqp_env.reproduce.cells import cell
from cqp_env.reproduce.chapter4.leaderboard import leaderboard_markdown
from cqp_env.runs.report import headroom_table, summary_table
from cqp_env.testing import Comparison

VALUES = [0.61, 0.72, 0.58, 0.80, 0.66]


def t_cell(values, digits=3) -> str:
    """'mean ± half' from scipy's own t interval of the mean."""
    values = np.asarray(values, dtype=float)
    low, high = scipy.stats.t.interval(0.95, len(values) - 1, loc=values.mean(), scale=scipy.stats.sem(values))
    return f"{values.mean():.{digits}f} ± {(high - low) / 2:.{digits}f}"


def test_the_interval_is_students_t_and_says_so():
    assert format_interval(VALUES) == t_cell(VALUES)
    assert format_interval(VALUES, digits=4) == t_cell(VALUES, 4)
    assert labelled_interval(VALUES) == f"{t_cell(VALUES)} (mean ± 95 % CI (t), n = 5)"
    assert interval_label(5) == "mean ± 95 % CI (t), n = 5"
    half = float(t_cell(VALUES, 6).split(" ± ")[1])
    assert half > 1.96 * np.std(VALUES, ddof=1) / np.sqrt(5)  # wider than the normal interval at five values


def test_below_three_values_the_values_themselves():
    assert format_interval([0.7004, 0.712]) == "0.700, 0.712" and interval_label(2) == "values, n = 2"
    assert format_interval([0.5]) == "0.500" and labelled_interval([0.5]) == "0.500 (values, n = 1)"
    assert format_interval([]) == "—" and format_interval([np.nan, np.nan]) == "—"
    assert format_interval([0.5, np.nan, 0.7, 0.9]) == t_cell([0.5, 0.7, 0.9])  # non-finite values left out
    assert format_interval([-0.02, 0.01], signed=True) == "-0.020, +0.010"


def test_a_diverging_figure_prints_in_scientific_notation():
    huge = [3.1e89, 4.2e89, 5.0e89]
    text = format_interval(huge, digits=1)
    assert len(text) < 22 and text.startswith("4.10e+89 ± ") and "e+89" in text.split(" ± ")[1]
    assert format_interval([-2.5e7, 12.0], signed=True) == "-2.50e+07, +12.000"
    assert format_interval([999999.0]) == "999999.000"


def test_a_standard_deviation_is_labelled():
    assert format_sd(VALUES) == f"{np.mean(VALUES):.3f} (sd {np.std(VALUES, ddof=1):.3f}, n = 5)"


def test_report_tables():
    runs = {"frozen": [({"accuracy": v}, None) for v in VALUES], "adagrad": [({"accuracy": v}, None) for v in (0.7, 0.8)]}
    lines = summary_table(runs, ["accuracy"]).splitlines()
    assert lines[2] == f"| frozen | 5 | {t_cell(VALUES, 4)} |" and lines[3] == "| adagrad | 2 | 0.7000, 0.8000 |"
    segment = lambda f, o: {"name": "a", "frames": 3, "frozen": {"accuracy": f}, "oracle": {"accuracy": o},
                            "loss_oracle": {"accuracy": f}}
    oracles = {(k, "{}"): {"segments": [segment(v, v + 0.1 * k)]} for k, v in enumerate(VALUES[:3])}
    row = headroom_table(oracles).splitlines()[2]
    assert t_cell([0.0, 0.1, 0.2], 4) in row and t_cell(VALUES[:3], 4) in row


def test_compare_learners_table_and_markdown():
    runs = [{"learner": "a", "seed": s, "recovery": r, "accuracy": r, "macro_f1": r, "loss": 10 * r, "resets": 0}
            for s, r in enumerate(VALUES)]
    comparison = Comparison("s", 5, [3], runs)
    text, markdown = str(comparison), comparison.markdown()
    assert "mean ± 95 % CI (t), n = 5 seeds" in text and t_cell(VALUES) in text and "± 0.0" not in text
    assert markdown.splitlines()[0] == "s: mean ± 95 % CI (t), n = 5 seeds, unpaired"
    assert markdown.splitlines()[5].startswith(f"| a | {t_cell(VALUES)} |")


def test_reproduce_cells_and_the_leaderboard():
    assert cell(VALUES) == t_cell(VALUES) and cell(None) == "—" and cell([None, None]) == "—"
    assert cell([0.7004, None, 0.712]) == "0.700, 0.712"  # an undefined world (JSON null) is left out
    entry = {f"{k}_per_seed": VALUES for k in ("recovery", "final_accuracy", "regret")}
    board = {"sc": {"headroom": (0.1, 0.02), "headroom_per_seed": VALUES[:2], "losses": {"thesis": {"adagrad": entry}},
                    "verdict": {"thesis": "."}}}
    text = leaderboard_markdown(board, "about")
    assert "every level mean ± 95 % CI (t), n = 5 worlds, unpaired" in text
    assert "oracle headroom after the switch 0.610, 0.720;" in text
    assert f"| adagrad | {t_cell(VALUES)} | {t_cell(VALUES)} | {t_cell(VALUES)} |" in text


@pytest.mark.parametrize("n", [3, 10, 30])
def test_the_half_width_holds_for_other_n(n):
    values = np.random.default_rng(n).normal(0.7, 0.05, n)
    assert format_interval(values, digits=5) == t_cell(values, 5) and interval_label(n).endswith(f"n = {n}")


def test_plot_bands_are_the_t_interval_and_below_three_values_each_curve():
    """The report's and reproduce's curves over seeds or worlds (plot_style.seed_curves): the mean inside scipy's t
    band from three curves on, each curve itself below three."""
    from cqp_env.reproduce.plots import pyplot
    from cqp_env.runs.plot_style import seed_curves

    plt = pyplot()
    curves = np.random.default_rng(0).normal(0.7, 0.05, (3, 4))
    figure, (ax, few) = plt.subplots(1, 2)
    seed_curves(ax, range(4), curves, "a", "#000000")
    (line,) = ax.get_lines()
    np.testing.assert_allclose(line.get_ydata(), curves.mean(axis=0))
    edges = ax.collections[0].get_paths()[0].vertices
    for x, column in enumerate(curves.T):
        low, high = scipy.stats.t.interval(0.95, 2, loc=column.mean(), scale=scipy.stats.sem(column))
        at = edges[np.isclose(edges[:, 0], x), 1]
        assert at.min() == pytest.approx(low) and at.max() == pytest.approx(high)
    seed_curves(few, range(4), curves[:2], "a", "#000000")
    assert not few.collections and [list(l.get_ydata()) for l in few.get_lines()] == curves[:2].tolist()
    plt.close(figure)
