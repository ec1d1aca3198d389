"""Paired statistics and verdicts (cqp_env.core.paired): scipy's t interval and Wilcoxon test as references, the
verdict rules, Holm over a family, and the sequential boundary's error rate and power simulated."""
import math

import numpy as np
import pytest
from scipy import stats

from cqp_env.core.paired import (decide, decide_family, decided_count, difference_cell, pair_runs, t_interval,
                                 worlds_needed)
from cqp_env.testing import decide as public_decide


def test_fixed_n_interval_is_scipys_t_interval():
    rng = np.random.default_rng(0)
    for n in (2, 3, 5, 20, 50):
        d = rng.normal(0.01, 0.03, n)
        decision = decide(d, delta=0.01)
        low, high = stats.t.interval(0.95, n - 1, loc=d.mean(), scale=stats.sem(d))
        assert decision.low == pytest.approx(low, abs=1e-9) and decision.high == pytest.approx(high, abs=1e-9)
        assert decision.wilcoxon_p == pytest.approx(stats.wilcoxon(d).pvalue)
        assert decision.n == n and decision.mean == pytest.approx(d.mean())


def test_verdict_rules():
    assert decide([0.03, 0.02, 0.025, 0.028], delta=0.01).verdict == "better"
    assert decide([-0.03, -0.02, -0.025, -0.028], delta=0.01).verdict == "worse"
    assert decide([0.001, -0.001, 0.0005, -0.0004, 0.0002], delta=0.01).verdict == "equivalent"
    assert decide([0.05, -0.04, 0.03, -0.06], delta=0.01).verdict == "undecided"
    assert decide([0.02], delta=0.01).verdict == "undecided"
    # a difference beyond 0 wins over equivalence, even inside ±δ
    tiny = decide([0.0020, 0.0021, 0.0019, 0.0020, 0.0022], delta=0.01)
    assert tiny.verdict == "better" and tiny.high < 0.01
    # identical on every world: equivalent, no division by zero; one constant non-zero gain: better
    same = decide(np.zeros(5), delta=0.01)
    assert same.verdict == "equivalent" and same.low == same.high == 0 and same.worlds_needed == 2
    assert decide(np.full(4, 0.03), delta=0.01).verdict == "better"
    assert public_decide is decide


def test_equivalence_is_two_one_sided_tests():
    """'equivalent' exactly when both one-sided t-tests against ±δ reject at α (scipy's ttest_1samp)."""
    rng = np.random.default_rng(1)
    for _ in range(200):
        d = rng.normal(rng.uniform(-0.012, 0.012), rng.uniform(0.001, 0.01), rng.integers(3, 25))
        upper = stats.ttest_1samp(d, 0.01, alternative="less").pvalue
        lower = stats.ttest_1samp(d, -0.01, alternative="greater").pvalue
        decision = decide(d, delta=0.01)
        if decision.verdict in ("better", "worse"):
            assert stats.ttest_1samp(d, 0).pvalue < 0.05
        else:
            assert stats.ttest_1samp(d, 0).pvalue >= 0.05
            assert (decision.verdict == "equivalent") == (max(upper, lower) < 0.05)


def test_worlds_needed_is_the_smallest_n_whose_half_width_is_delta():
    d = np.array([0.01, 0.05, -0.02, 0.03, 0.0, 0.04])
    sd = d.std(ddof=1)
    n = worlds_needed(d, 0.01)
    half = lambda k: stats.t.ppf(0.975, k - 1) * sd / math.sqrt(k)
    assert half(n) <= 0.01 < half(n - 1)
    assert worlds_needed([0.1], 0.01) is None


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="delta"):
        decide([0.1, 0.2], delta=0)
    with pytest.raises(ValueError, match="max_n"):
        decide([0.1, 0.2], delta=0.01, sequential=True)
    with pytest.raises(ValueError, match="max_n"):
        decide(np.ones(5), delta=0.01, sequential=True, max_n=4)
    with pytest.raises(ValueError, match="finite"):
        decide([0.1, float("nan")], delta=0.01)


def _with_p(base, p):
    """`base` shifted so that its two-sided one-sample t-test against 0 has p-value `p`."""
    base = np.asarray(base, dtype=np.float64)
    n = len(base)
    return base - base.mean() + stats.t.ppf(1 - p / 2, n - 1) * stats.sem(base)


def test_holm_steps_down_over_the_family():
    rng = np.random.default_rng(2)
    first, second = _with_p(rng.normal(0, 0.01, 10), 0.035), _with_p(rng.normal(0, 0.01, 10), 0.045)
    strong = rng.normal(0.05, 0.01, 10)
    assert decide(first, delta=0.001).verdict == decide(second, delta=0.001).verdict == "better"  # each alone
    # two p-values between α/2 and α: Holm's first step (α/2) fails, so neither is declared
    pair = decide_family({"first": first, "second": second}, delta=0.001)
    assert pair["first"].verdict == pair["second"].verdict == "undecided"
    # beside a strong one, the first step passes and the next is tested at α/2, the last at α
    family = decide_family({"second": second, "strong": strong, "first": first}, delta=0.001)
    assert [family[k].verdict for k in ("strong", "first", "second")] == ["better", "undecided", "undecided"]
    trio = decide_family({"strong": strong, "also": rng.normal(0.05, 0.01, 10), "first": first}, delta=0.001)
    assert trio["first"].verdict == "better" and "step 3" in trio["first"].adjustment
    assert list(family) == ["second", "strong", "first"]


def test_pairing_is_by_key_not_position():
    def run(learner, seed, value, loss="tuned"):
        return {"learner": learner, "seed": seed, "world_seeds": [3000 + 10 * seed], "recovery": value,
                "key_fields": {"learner": learner, "seed": seed, "loss": loss, "segments": [seed]}}
    ours = [run("a", 2, 0.7), run("a", 0, 0.5), run("a", 1, 0.6), run("a", 5, 0.9)]
    theirs = [run("b", 0, 0.4), run("b", 1, 0.6), run("b", 2, 0.5), run("b", 3, 0.1), run("b", 1, 0.0, loss="thesis")]
    pairing = pair_runs(ours, theirs, lambda s: s["recovery"])
    assert [u["run_seed"] for u in pairing.units] == [0, 1, 2]
    assert np.allclose(pairing.differences, [0.1, 0.0, 0.2])
    assert (pairing.only_learner, pairing.only_baseline) == (1, 2)
    with pytest.raises(ValueError, match="same worlds"):
        pair_runs(ours + [run("a", 0, 0.1)], theirs, lambda s: s["recovery"])


# ---------------------------------------------------------------------------------- optional stopping, simulated
LOOKS = tuple(range(3, 31, 3))  # a look every three worlds, up to 30
CONTESTS = 2000


def _stop_at_first_decision(draws, rule) -> str:
    for n in LOOKS:
        verdict = rule(draws[:n])
        if verdict in ("better", "worse"):
            return verdict
    return "undecided"


def _sequential(d):
    return decide(d, delta=0.01, sequential=True, max_n=LOOKS[-1]).verdict


def _naive(d):
    """Stop at the first look with p < 0.05: the fixed-n test applied at every look."""
    return decide(d, delta=0.01).verdict


def _rate(sampler, rule, seed) -> float:
    rng = np.random.default_rng(seed)
    stops = [_stop_at_first_decision(sampler(rng), rule) for _ in range(CONTESTS)]
    return float(np.mean([s in ("better", "worse") for s in stops]))


NOISE = {"normal": lambda rng: rng.normal(0.0, 0.03, LOOKS[-1]),
         "heavy-tailed (t, 2 df)": lambda rng: 0.03 * rng.standard_t(2, LOOKS[-1])}
MONTE_CARLO = 3 * math.sqrt(0.05 * 0.95 / CONTESTS)  # three standard errors of a 5 % rate over the contests


@pytest.mark.parametrize("noise", sorted(NOISE))
def test_sequential_boundary_keeps_false_verdicts_at_alpha(noise):
    rate = _rate(NOISE[noise], _sequential, seed=10)
    print(f"false verdicts, {noise}: {rate:.4f} of {CONTESTS} contests")
    assert rate <= 0.05 + MONTE_CARLO


def test_sequential_boundary_finds_a_difference_of_one_sd():
    rate = _rate(lambda rng: rng.normal(0.03, 0.03, LOOKS[-1]), _sequential, seed=11)
    print(f"power at one SD by 30 worlds: {rate:.4f}")
    assert rate >= 0.80


def test_naive_stopping_fails_the_error_rate_test():
    """The same test with the naive rule: its error rate is far above α, so the test above can fail."""
    rate = _rate(NOISE["normal"], _naive, seed=10)
    print(f"false verdicts of the naive rule: {rate:.4f}")
    assert rate > 0.05 + MONTE_CARLO


def test_difference_cells_and_the_count_of_decided_verdicts():
    better = decide([0.03, 0.02, 0.025, 0.028], delta=0.01)
    low, high = t_interval([0.03, 0.02, 0.025, 0.028])
    assert difference_cell(better) == f"+0.026 ({low:+.3f} to {high:+.3f}) better"
    assert difference_cell(decide([0.02], delta=0.01)) == "+0.020 undecided"
    assert difference_cell(decide([], delta=0.01)) == "—"
    assert difference_cell(decide([3e7, 4e7, 5e7], delta=0.01)).startswith("+4.00e+07 (")
    undecided = decide([0.05, -0.04, 0.03, -0.06], delta=0.01)
    assert decided_count(d.verdict for d in (better, undecided, better)) == "2 of 3 decided (2 better)"
    assert decided_count([undecided.verdict]) == "0 of 1 decided"
