"""The experiment registry and its command: one line per experiment, a mistyped name a one-line error with the
closest name and exit status 2, comparisons that ignore the conditions a run was measured under."""
import pytest

from cqp_env.cli import main
from cqp_env.experiments import study
from cqp_env.experiments.registry import EXPERIMENTS, RECORDS


def test_list_gives_one_line_per_experiment(capsys):
    assert main(["experiment", "--list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == [*EXPERIMENTS, *RECORDS]


def test_a_mistyped_name_names_the_closest(capsys):
    assert main(["experiment", "flagshp"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "did you mean flagship?" in err


@pytest.mark.parametrize("name", sorted(EXPERIMENTS))
def test_every_experiment_declares_its_page_and_both_variants(name):
    module = EXPERIMENTS[name]
    assert (study.REPO / module.PAGE).exists() and set(module.PARAMETERS) == {"full", "quick"}
    assert module.SUMMARY and "\n" not in module.SUMMARY


def test_differences_name_the_entry_and_leave_the_conditions_out():
    stored = {"a": [1, 0.5, "x"], "conditions": {"seconds": 3}}
    assert study.differences(stored, {"a": [1, 0.5 + 1e-12, "x"], "conditions": {"seconds": 9}}) == []
    assert study.differences(stored, {"a": [1, 0.6, "x"]}) == ["/a/1: 0.5 stored, 0.6 now"]
    assert study.differences(stored, {"a": [1]}) == ["/a: 3 entries stored, 1 now"]
