"""cqp_env.testing: seeded learner-vs-baseline comparisons on a small problem-level switch scenario."""
from pathlib import Path

import numpy as np
import pytest

import learners
from cqp_env.scenarios import load_scenario
from cqp_env.testing import Comparison, _learner, assert_recovers, compare_learners

SHIPPED_FILE = Path(__file__).resolve().parents[1] / "scenarios" / "problems_switch_small.yaml"

# a smaller copy of scenarios/problems_switch_small.yaml: +1.5 building-logit bias after 15 frames
SWITCH = {
    "name": "testing_switch",
    "segments": [
        {"name": "before", "problems": {"m": 200}, "frames": 15, "seed": 1},
        {"name": "after", "problems": {"m": 200, "bias": [0, 0, 0, 1.5, 0, 0, 0]}, "frames": 20, "seed": 2},
    ],
    "env": {"B": 3, "gradient": "autodiff", "iterations": 25},
    "recovery_frames": 15,
}


class SignSGD(learners.Learner):
    """A user's own (unregistered) policy: fixed-size steps against the gradient's sign."""

    def update(self, obs, grad):
        return -0.01 * np.sign(grad)


# SGD at a huge rate: every step is clipped to the env's max_delta, Θ is wrecked within a few windows
WRECK = "sgd:lr=1000.0"


@pytest.fixture(scope="module")
def table():
    return compare_learners({"frozen": "frozen", "adagrad": "adagrad", "sign": SignSGD()}, SWITCH, seeds=(0,))


def test_compare_learners_table(table):
    assert isinstance(table, Comparison) and table.learners == ["frozen", "adagrad", "sign"]
    assert table.switch_frames == [15] and table.within == 15
    text = str(table)
    print(text)
    assert "adagrad" in text and "recovery" in text
    for metric in ("recovery", "accuracy", "macro_f1"):
        assert all(0.0 <= v <= 1.0 for v in table.mean(metric).values())
    assert table.values("frozen", "resets").tolist() == [0]
    assert table.mean("loss")["adagrad"] < table.mean("loss")["frozen"]  # learning lowers the loss it follows


def test_compare_learners_is_seeded(table):
    again = compare_learners({"adagrad": "adagrad"}, SWITCH, seeds=(0,))
    assert again.runs[0] == next(r for r in table.runs if r["learner"] == "adagrad")


def test_assert_recovers_asks_for_the_verdict_better_and_fails_with_the_table():
    result = assert_recovers("frozen", baseline=WRECK, scenario=SWITCH, seeds=(0, 1, 2))
    assert result.decisions()["learner"].verdict == "better"
    print(result)
    with pytest.raises(AssertionError, match=r"equivalent, mean gain \+0.000.*\n.*scenario testing_switch"):
        assert_recovers("frozen", baseline="frozen", scenario=SWITCH, seeds=(0, 1))
    with pytest.raises(AssertionError, match=r"undecided, mean gain \+.* over 1 seeds"):
        assert_recovers("frozen", baseline=WRECK, scenario=SWITCH, seeds=(0,))


def test_margin_is_deprecated_and_taken_as_delta():
    with pytest.warns(DeprecationWarning, match="margin"):
        result = assert_recovers("frozen", baseline=WRECK, scenario=SWITCH, seeds=(0, 1, 2), margin=0.05)
    assert result.delta == 0.05
    with pytest.warns(DeprecationWarning):
        assert assert_recovers("frozen", baseline=WRECK, scenario=SWITCH, seeds=(0, 1, 2), margin=0.0).delta == 0.01


def test_the_table_pairs_every_learner_with_the_baseline(table):
    decisions = table.decisions()
    assert table.baseline_name == "frozen" and set(decisions) == {"adagrad", "sign"}
    assert all(d.n == 1 and d.verdict == "undecided" for d in decisions.values())  # one seed decides nothing
    text = str(table).splitlines()
    assert "paired" in text[1] and "Holm over 2 learners" in text[1] and text[3].endswith("baseline")
    with pytest.raises(ValueError, match="baseline 'adagrd' is not among"):
        compare_learners(["frozen"], SWITCH, seeds=(0,), baseline="adagrd")


def test_scenario_name_resolves_to_shipped_file_from_any_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for name in ("problems_switch_small", "problems_switch_small.yaml"):
        path = load_scenario(name).path  # inside the package; in a clone, a link to the top-level scenarios/
        assert path.parent.name == "shipped" and path.resolve() == SHIPPED_FILE.resolve()
    (tmp_path / "problems_switch_small.yaml").write_text("name: mine\nsegments: [{name: a, problems: {m: 20}, frames: 2}]\n")
    assert load_scenario("problems_switch_small.yaml").name == "mine"  # a file of that name here comes first
    with pytest.raises(ValueError, match="no_such_scenario"):
        load_scenario("no_such_scenario")


def test_errors():
    single = {**SWITCH, "segments": SWITCH["segments"][:1]}
    with pytest.raises(ValueError, match="has no switch"):
        compare_learners(["frozen"], single, seeds=(0,))
    with pytest.raises(ValueError, match="within must be a positive number of frames, got 0"):
        compare_learners(["frozen"], SWITCH, within=0)
    with pytest.raises(TypeError, match="a learner must be a spec string"):
        _learner(3.5)
    with pytest.raises(TypeError, match="not a learners.Learner"):
        _learner(lambda: "adagrad")
    with pytest.raises(KeyError, match="unknown learner"):
        _learner("adagrd")


def test_markdown_table_gives_the_t_interval_over_seeds_and_a_single_seed_alone():
    import scipy.stats

    runs = [{"learner": "a", "seed": s, "recovery": r, "accuracy": 0.6, "macro_f1": 0.4, "loss": 3.0, "resets": s}
            for s, r in enumerate([0.5, 0.7, 0.9])]
    runs.append({"learner": "b", "seed": 0, "recovery": 0.25, "accuracy": 0.5, "macro_f1": 0.3, "loss": 2.0, "resets": 0})
    table = Comparison("s", 5, [3], runs).markdown().splitlines()
    low, high = scipy.stats.t.interval(0.95, 2, loc=0.7, scale=scipy.stats.sem([0.5, 0.7, 0.9]))
    assert table[0] == "s: mean ± 95 % CI (t) over n = 1/3 seeds, unpaired"
    assert table[1].startswith("Δ recovery vs a: Δ mean (95 % CI (t), paired) and verdict by seed")
    assert table[5] == f"| a | 0.700 ± {(high - low) / 2:.3f} | 0.600 ± 0.000 | 0.400 ± 0.000 | 3.0 ± 0.0 | 1.0 | baseline |"
    assert table[6] == "| b | 0.250 | 0.500 | 0.300 | 2.0 | 0.0 | -0.250 undecided |"
