"""CQP / QP solver, null-space reduction and exact enumeration, held to closed forms, dense full-space
re-implementations of Algorithm 5 and brute force on tiny CRFs."""
import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cqp_env.core.classes import N_CLASSES
from cqp_env.crf import FrameProblem, objective, random_problem, relaxed_objective, solve, solve_relaxed
from cqp_env.crf.cqp import coefficients, fixed_point_step, initial_mu
from cqp_env.crf.model import label_matrices, pairwise_potentials
from cqp_env.crf.reduction import reduce_problem, reduced_objective

TINY = dict(regions=3, segment_size=3, coverage=1.0, group_ground=True)  # m=12 → 4..12 reduced nodes


def make_problem(unary, edges, group, dissim=None):
    m = len(unary)
    edges = np.asarray(edges, dtype=int).reshape(-1, 2)
    unary = np.asarray(unary, dtype=float)
    total = unary.sum(1, keepdims=True)
    plda = np.where(total > 0, unary / np.where(total > 0, total, 1), 1.0 / N_CLASSES)
    return FrameProblem(
        unary=unary, edges=edges, dissim=np.full(len(edges), 0.3) if dissim is None else dissim,
        group=np.asarray(group), laser_hit=np.zeros(m, bool), on_ground=np.zeros(m, bool),
        fcn=-np.ones(m, int), plda=plda, agree=-np.ones(m, int), differ=np.zeros((m, N_CLASSES), bool),
        gt=-np.ones(m, int), size=np.ones(m, int))


def simplex_rows(rng, n):
    x = rng.random((n, N_CLASSES))
    return x / x.sum(1, keepdims=True)


def dense_z(problem, constrained=True):
    """The 0/1 null-space basis of Figure 3.3 built from the group ids, over the (m·7) indicator vector."""
    node = reduce_problem(problem, constrained=constrained).node
    z_nodes = np.zeros((problem.m, node.max() + 1))
    z_nodes[np.arange(problem.m), node] = 1
    return np.kron(z_nodes, np.eye(N_CLASSES))


def dense_full(problem, theta, pairwise):
    """Linear term b and symmetric Q of the full relaxed objective bᵀY + ½YᵀQY (Eq. 3.12, signs flipped)."""
    unary_w, a, b = label_matrices(theta)
    same, diff = pairwise_potentials(problem, pairwise)
    n = problem.m * N_CLASSES
    q = np.zeros((n, n))
    for (i, j), s, d in zip(problem.edges, same, diff):
        table = s * a + d * b
        q[i * 7:(i + 1) * 7, j * 7:(j + 1) * 7] += table
        q[j * 7:(j + 1) * 7, i * 7:(i + 1) * 7] += table.T
    return (problem.unary * unary_w).ravel(), q


# ----------------------------------------------------------------------------------------- the objective
def test_objective_matches_hand_computed_double_sum():
    unary = np.array([[0.5, 0.2, 0.1, 0.1, 0.05, 0.05, 0.0],
                      [0.3, 0.4, 0.1, 0.1, 0.05, 0.05, 0.0],
                      [0.1, 0.6, 0.1, 0.1, 0.05, 0.05, 0.0]])
    problem = make_problem(unary, [(0, 1), (1, 2)], [-1, -1, -1])
    theta = np.arange(1, 22) / 10.0  # unary 0.1..0.7, on 0.8..1.4, off 1.5..2.1
    labels = np.array([0, 0, 1])
    # Eq. 4.4a: Σ_i θ_u ψ + Σ_i Σ_{j∈N(i)} θ_pq ψ_ij with ψ = 1 (equal) / 0.01 (different), θ_pq from p
    unary_part = 0.1 * 0.5 + 0.1 * 0.3 + 0.2 * 0.6
    pair_01 = 0.8 * 1.0 + 0.8 * 1.0                 # (0,0) from both ends
    pair_12 = 1.5 * 0.01 + 1.6 * 0.01               # node 1 sees label 0 → off[0]; node 2 sees 1 → off[1]
    assert objective(problem, theta, labels) == pytest.approx(unary_part + pair_01 + pair_12, rel=1e-12)
    grouped = make_problem(unary, [(0, 1), (1, 2)], [0, 0, -1])
    assert objective(grouped, theta, [0, 1, 1]) == -np.inf
    assert objective(grouped, theta, [0, 1, 1], constrained=False) > -np.inf


# ----------------------------------------------------------------------------------------- the reduction
@pytest.mark.parametrize("pairwise", ["constant", "contrast"])
@pytest.mark.parametrize("constrained", [True, False])
def test_reduced_objective_equals_full_objective_of_z_mu(pairwise, constrained):
    rng = np.random.default_rng(3)
    for seed in range(5):
        problem = random_problem(40, seed=seed, regions=4, segment_size=4)
        theta = rng.uniform(0.2, 2.0, 21)
        reduction = reduce_problem(problem, pairwise, constrained)
        assert reduction.w < problem.m if constrained else reduction.w == problem.m
        mu_r = simplex_rows(rng, reduction.w)
        full = relaxed_objective(problem, theta, reduction.expand(mu_r), pairwise)
        assert reduced_objective(reduction, theta, mu_r) == pytest.approx(full, rel=1e-12)
        # and against Zᵀ of the dense full problem: bᵀZR + ½ RᵀZᵀQZR
        b, q = dense_full(problem, theta, pairwise)
        z = dense_z(problem, constrained)
        r = mu_r.ravel()
        assert full == pytest.approx(b @ z @ r + 0.5 * r @ (z.T @ q @ z) @ r, rel=1e-10)


def test_reduction_is_cached_per_problem_and_form():
    problem = random_problem(60, seed=1)
    assert reduce_problem(problem) is reduce_problem(problem)
    assert reduce_problem(problem, "contrast") is not reduce_problem(problem)
    assert reduce_problem(problem).ratio == pytest.approx(0.01)
    before = reduce_problem(problem)
    problem.unary = problem.unary * 2.0  # a replaced field invalidates the cached reduction
    assert reduce_problem(problem) is not before
    np.testing.assert_allclose(reduce_problem(problem).unary, 2.0 * before.unary)
    assert reduce_problem(problem, "contrast").ratio is None


@pytest.mark.parametrize("pairwise", ["constant", "contrast"])
def test_solver_iterates_equal_dense_algorithm_5_on_the_full_problem(pairwise):
    """Algorithm 5 verbatim with dense matrices: Z, ρ = Zᵀb, τ = ZᵀQZ, q = ρ + τR, multiplicative update."""
    problem = random_problem(30, seed=7, regions=3, segment_size=4)
    theta = np.random.default_rng(0).uniform(0.3, 1.5, 21)
    b, q_full = dense_full(problem, theta, pairwise)
    z = dense_z(problem)
    rho, tau = z.T @ b, z.T @ q_full @ z
    w = z.shape[1] // N_CLASSES
    mu = rho.reshape(w, N_CLASSES) / rho.reshape(w, N_CLASSES).sum(1, keepdims=True)
    result = solve_relaxed(problem, theta, pairwise=pairwise, tol=0.0, max_iter=30)
    for _ in range(result.iterations):
        grad = (rho + tau @ mu.ravel()).reshape(w, N_CLASSES)
        mu = mu * grad / (mu * grad).sum(1, keepdims=True)
    np.testing.assert_allclose(result.reduced_mu, mu, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(result.mu, (z @ mu.ravel()).reshape(problem.m, N_CLASSES), rtol=1e-9, atol=1e-12)
    # the solver's labels are those of the full problem with the group ties imposed
    assert np.array_equal(result.labels, (z @ mu.ravel()).reshape(problem.m, N_CLASSES).argmax(1))


# ----------------------------------------------------------------------------------------- the update
@pytest.mark.parametrize("pairwise", ["constant", "contrast"])
@pytest.mark.parametrize("constrained", [True, False])
def test_baum_eagon_objective_never_decreases(pairwise, constrained):
    rng = np.random.default_rng(11)
    for seed in range(4):
        problem = random_problem(200, seed=seed)
        theta = rng.uniform(0.05, 3.0, 21)
        reduction = reduce_problem(problem, pairwise, constrained)
        coef = coefficients(reduction, theta)
        assert np.all(coef.shift == 0)  # Θ ≥ 0: the thesis's update, unshifted
        mu = initial_mu(coef)
        values = []
        for _ in range(60):
            values.append(relaxed_objective(problem, theta, reduction.expand(mu), pairwise))
            mu = fixed_point_step(reduction, coef, mu).mu_next
        steps = np.diff(values)
        assert steps.min() >= -1e-10 * abs(values[-1]), steps.min()


def test_negative_theta_is_shifted_not_clipped_and_fixed_points_kept():
    problem = random_problem(300, seed=4)
    theta = np.ones(21)
    theta[[1, 9, 15, 17]] = [-0.4, -0.8, -1.5, 0.2]
    reduction = reduce_problem(problem)
    coef = coefficients(reduction, theta)
    assert np.any(coef.shift > 0)
    mu = initial_mu(coef)
    for _ in range(50):
        step = fixed_point_step(reduction, coef, mu)
        assert step.q.min() >= -1e-12  # q ≥ 0 on the simplex after the per-node shift
        mu = step.mu_next
    np.testing.assert_allclose(mu.sum(1), 1, atol=1e-12)
    # a fixed point of the shifted update is one of the unshifted problem: q − c is equal on μ's support
    result = solve_relaxed(problem, theta, tol=0.0, max_iter=3000)
    step = fixed_point_step(reduction, coef, result.reduced_mu)
    support = result.reduced_mu > 1e-3
    q = np.where(support, step.q - coef.shift[:, None], np.nan)
    spread = np.nanmax(q, 1) - np.nanmin(q, 1)
    assert np.median(spread) < 1e-6 * np.abs(step.q).max()
    assert np.isfinite(solve(problem, theta, "cqp").objective)


def test_cqp_labels_are_argmax_and_groups_share_one_label():
    problem = random_problem(1600, seed=2)
    solution = solve(problem, np.ones(21), "cqp")
    assert solution.labels.shape == (1600,) and solution.mu.shape == (1600, 7)
    assert np.array_equal(solution.labels, solution.mu.argmax(1))
    grouped = problem.group >= 0
    for g in np.unique(problem.group[grouped])[:50]:
        assert len(np.unique(solution.labels[problem.group == g])) == 1
    assert solution.objective == pytest.approx(objective(problem, np.ones(21), solution.labels))
    assert solution.converged and 1 <= solution.iterations < 200
    # the laser constraints help on planted truth: CQP beats the unary classifier and the QP
    accuracy = {m: (solve(problem, np.ones(21), m).labels == problem.gt).mean() for m in ("unary", "qp", "cqp")}
    print("accuracy on random_problem(1600):", accuracy)
    assert accuracy["cqp"] > accuracy["unary"] + 0.1


def test_qp_equals_cqp_without_groups():
    problem = random_problem(200, seed=5, coverage=0.0)
    assert problem.n_groups == 0
    a, b = solve(problem, np.ones(21), "cqp"), solve(problem, np.ones(21), "qp")
    assert np.array_equal(a.labels, b.labels) and np.allclose(a.mu, b.mu)


def test_unary_method_is_argmax_of_plain_unaries():
    problem = random_problem(100, seed=6)
    theta = np.random.default_rng(1).uniform(0.1, 3, 21)
    solution = solve(problem, theta, "unary")
    assert np.array_equal(solution.labels, problem.unary.argmax(1))
    np.testing.assert_allclose(solution.mu.sum(1), 1)


@pytest.mark.parametrize("bad", [dict(tol=-1.0), dict(max_iter=0), dict(max_iter=2.5)])
def test_bad_solver_options_are_named(bad):
    problem = random_problem(30, seed=0)
    with pytest.raises(ValueError, match=next(iter(bad))):
        solve(problem, np.ones(21), "cqp", **bad)
    with pytest.raises(ValueError, match="theta"):
        solve_relaxed(problem, np.ones(20))


# ----------------------------------------------------------------------------------------- exact
def brute_force(problem, theta, pairwise, constrained):
    best, best_labels = -np.inf, None
    for labels in itertools.product(range(N_CLASSES), repeat=problem.m):
        value = objective(problem, theta, np.array(labels), constrained=constrained, pairwise=pairwise)
        if value > best:
            best, best_labels = value, np.array(labels)
    return best, best_labels


@pytest.mark.parametrize("constrained", [True, False])
def test_exact_matches_brute_force_over_superpixels(constrained):
    rng = np.random.default_rng(21)
    for seed in range(2):
        m = 4
        unary = rng.random((m, N_CLASSES))
        edges = [(0, 1), (1, 2), (2, 3), (0, 3), (0, 2)]
        problem = make_problem(unary, edges, [0, 0, -1, -1], dissim=rng.random(5))
        theta = np.concatenate([rng.uniform(0.5, 2, 7), rng.uniform(-0.5, 1, 14)])
        for pairwise in ("constant", "contrast"):
            value, _ = brute_force(problem, theta, pairwise, constrained)
            solution = solve(problem, theta, "exact", pairwise=pairwise, constrained=constrained)
            assert solution.objective == pytest.approx(value, rel=1e-12)
            assert not (constrained and solution.labels[0] != solution.labels[1])


def test_exact_split_enumeration_equals_plain_enumeration():
    """w = 6 > 5 exercises the listed-outer / broadcast-inner split; compare with scoring every labelling
    of the reduced nodes directly on the superpixel graph (Eq. 4.4a, vectorised over labellings)."""
    checked = 0
    for seed in range(40):
        problem = random_problem(12, seed=seed, **TINY)
        reduction = reduce_problem(problem)
        if reduction.w != 6:
            continue
        theta = np.random.default_rng(seed).uniform(-0.5, 2, 21)
        labellings = np.indices((N_CLASSES,) * reduction.w).reshape(reduction.w, -1).T[:, reduction.node]
        unary_w, a, b = label_matrices(theta)
        same, diff = pairwise_potentials(problem, "contrast")
        li, lj = labellings[:, problem.edges[:, 0]], labellings[:, problem.edges[:, 1]]
        scores = (problem.unary * unary_w)[np.arange(problem.m), labellings].sum(1) + \
            (same * a[li, lj] + diff * b[li, lj]).sum(1)
        solution = solve(problem, theta, "exact", pairwise="contrast")
        assert solution.objective == pytest.approx(scores.max(), rel=1e-12)
        assert objective(problem, theta, labellings[scores.argmax()], pairwise="contrast") == pytest.approx(scores.max())
        checked += 1
        if checked == 2:
            break
    assert checked == 2


def test_exact_refuses_large_problems():
    problem = random_problem(60, seed=0, coverage=0.0)
    with pytest.raises(ValueError, match="at most 10 reduced nodes.*has 60"):
        solve(problem, np.ones(21), "exact")


def _compare_with_exact(theta, pairwise, n_seeds=300):
    hits, ratios = [], []
    for seed in range(n_seeds):
        problem = random_problem(12, seed=seed, **TINY)
        if not 4 <= reduce_problem(problem).w <= 7:
            continue
        best = solve(problem, theta, "exact", pairwise=pairwise).objective
        found = solve(problem, theta, "cqp", pairwise=pairwise).objective
        hits.append(np.isclose(found, best, rtol=1e-9))
        ratios.append(found / best)
    return len(hits), float(np.mean(hits)), float(np.mean(ratios)), float(np.min(ratios))


@pytest.mark.parametrize("pairwise, pair_weight, hit_floor, ratio_floor", [
    ("constant", 1.0, 0.85, 0.99),   # measured: hits 0.94, mean ratio 0.9999 (90 problems)
    ("constant", 0.1, 0.75, 0.96),   # weak pairwise, measured: hits 0.84, mean ratio 0.981
    ("contrast", 1.0, 0.50, 0.92),   # measured: hits 0.61, mean ratio 0.951
    ("contrast", 0.1, 0.55, 0.97),   # measured: hits 0.64, mean ratio 0.991
])
def test_cqp_against_exact_constrained_optimum(pairwise, pair_weight, hit_floor, ratio_floor):
    theta = np.ones(21)
    theta[7:] = pair_weight
    n, hit, mean_ratio, worst = _compare_with_exact(theta, pairwise)
    print(f"CQP vs exact, {pairwise} pairwise ×{pair_weight}: {n} problems, optimum reached {hit:.3f}, "
          f"mean objective ratio {mean_ratio:.4f}, worst {worst:.3f}")
    assert n >= 60
    assert hit >= hit_floor and mean_ratio >= ratio_floor


# ----------------------------------------------------------------------------------------- any valid input
@st.composite
def valid_problems(draw):
    m = draw(st.integers(1, 7))
    pairs = list(itertools.combinations(range(m), 2))
    chosen = draw(st.lists(st.sampled_from(pairs), unique=True, max_size=len(pairs))) if pairs else []
    chosen = sorted(chosen)
    values = st.floats(0, 5, allow_nan=False, allow_infinity=False)
    unary = np.array(draw(st.lists(st.lists(values, min_size=7, max_size=7), min_size=m, max_size=m)))
    raw_group = draw(st.lists(st.integers(-1, 3), min_size=m, max_size=m))
    used = sorted(set(g for g in raw_group if g >= 0))
    group = [used.index(g) if g >= 0 else -1 for g in raw_group]
    dissim = np.array(draw(st.lists(st.floats(0, 1), min_size=len(chosen), max_size=len(chosen))))
    theta = np.array(draw(st.lists(st.floats(-2, 3, allow_nan=False), min_size=21, max_size=21)))
    return make_problem(unary, chosen, group, dissim), theta


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(valid_problems(), st.sampled_from(["constant", "contrast"]))
def test_every_group_gets_one_label_on_any_valid_input(case, pairwise):
    problem, theta = case
    for method in ("cqp", "exact"):
        solution = solve(problem, theta, method, pairwise=pairwise)
        assert solution.labels.shape == (problem.m,)
        assert np.all(np.isfinite(solution.mu)) and np.allclose(solution.mu.sum(1), 1)
        for g in range(problem.n_groups):
            assert len(np.unique(solution.labels[problem.group == g])) == 1
        assert np.isfinite(solution.objective)
    assert solve(problem, theta, "cqp", pairwise=pairwise).objective <= \
        solve(problem, theta, "exact", pairwise=pairwise).objective + 1e-9
