"""The baseline inference methods of Table 3.2 (ICM, Gibbs/MCMC, LBP, α-expansion, robust Pⁿ HOP) held to
exact enumeration, brute-force move search and their defining invariants on tiny CRFs."""
import itertools

import numpy as np
import pytest

from cqp_env.core.classes import N_CLASSES
from cqp_env.crf import FrameProblem, objective, solve
from cqp_env.crf.colouring import independent_sets
from cqp_env.crf.conditional import LocalScores
from cqp_env.crf.expansion import alpha_expansion, energy, expansion_move
from cqp_env.crf.hop import RobustPn
from cqp_env.crf.icm import icm

BASELINES = ("icm", "mcmc", "lbp", "hop")


def tiny_problem(m=6, seed=0, edge_prob=0.5, edges=None, group=None):
    """A hand-built CRF: random unaries and dissimilarities on a random graph (or the given edges/groups)."""
    rng = np.random.default_rng(seed)
    if edges is None:
        pairs = np.array(list(itertools.combinations(range(m), 2)))
        edges = pairs[rng.random(len(pairs)) < edge_prob]
    edges = np.asarray(edges, dtype=int).reshape(-1, 2)
    unary = rng.random((m, N_CLASSES))
    if group is None:
        group = -np.ones(m, int)
    return FrameProblem(
        unary=unary, edges=edges, dissim=rng.random(len(edges)), group=np.asarray(group),
        laser_hit=np.zeros(m, bool), on_ground=np.zeros(m, bool), fcn=-np.ones(m, int),
        plda=unary / unary.sum(1, keepdims=True), agree=-np.ones(m, int), differ=np.zeros((m, N_CLASSES), bool),
        gt=-np.ones(m, int), size=np.ones(m, int),
    )


def random_theta(seed, low=0.2, high=2.0):
    return np.random.default_rng(1000 + seed).uniform(low, high, 21)


def moderate_theta(seed):
    """Θ whose pairwise terms are comparable to the unaries (not one label everywhere)."""
    rng = np.random.default_rng(2000 + seed)
    return np.concatenate([rng.uniform(0.5, 2.0, N_CLASSES), rng.uniform(0.05, 0.5, 2 * N_CLASSES)])


def potts_theta(pairwise_weight=1.0):
    """Θ for a Potts CRF: reward 2·w when neighbours agree, nothing otherwise."""
    return np.concatenate([np.ones(N_CLASSES), np.full(N_CLASSES, pairwise_weight), np.zeros(N_CLASSES)])


def all_labellings(m):
    return np.stack(np.unravel_index(np.arange(N_CLASSES ** m), (N_CLASSES,) * m), axis=1)


def enumerate_objectives(problem, theta, pairwise, labellings):
    """Eq. 4.4a of every labelling at once (vectorised), for max-marginals; checked against model.objective below."""
    from cqp_env.crf.model import label_matrices, pairwise_potentials, weighted_unary
    unary = weighted_unary(problem, theta)
    same, diff = pairwise_potentials(problem, pairwise)
    _, a, b = label_matrices(theta)
    value = unary[np.arange(problem.m), labellings].sum(1)
    li, lj = labellings[:, problem.edges[:, 0]], labellings[:, problem.edges[:, 1]]
    return value + (same * a[li, lj] + diff * b[li, lj]).sum(1)


def optimum(problem, theta, pairwise="constant", constrained=False):
    """Exact MAP (objective, labels) by enumeration ("exact")."""
    exact = solve(problem, theta, "exact", pairwise=pairwise, constrained=constrained)
    return exact.objective, exact.labels


def test_enumeration_matches_model_objective_and_exact():
    problem, theta = tiny_problem(5, seed=3), random_theta(3)
    labellings = all_labellings(5)[::97]
    for pairwise in ("constant", "contrast"):
        values = enumerate_objectives(problem, theta, pairwise, labellings)
        expected = [objective(problem, theta, y, constrained=False, pairwise=pairwise) for y in labellings]
        np.testing.assert_allclose(values, expected)
        assert enumerate_objectives(problem, theta, pairwise, all_labellings(5)).max() == pytest.approx(optimum(problem, theta, pairwise)[0])


# ----------------------------------------------------------------------------- shared machinery
@pytest.mark.parametrize("seed", range(4))
def test_colour_classes_are_independent_and_cover_the_graph(seed):
    problem = tiny_problem(40, seed=seed, edge_prob=0.15)
    sets = independent_sets(problem.m, problem.edges)
    colour = np.full(problem.m, -1)
    for c, nodes in enumerate(sets):
        assert np.all(colour[nodes] == -1)
        colour[nodes] = c
    assert np.all(colour >= 0)
    i, j = problem.edges.T
    assert np.all(colour[i] != colour[j])
    # greedy: every node of colour c > 0 has a neighbour of each smaller colour
    for node in range(problem.m):
        neighbours = np.concatenate([j[i == node], i[j == node]])
        assert set(range(colour[node])) <= set(colour[neighbours].tolist())


def test_local_scores_equal_objective_changes():
    problem, theta = tiny_problem(8, seed=1, edge_prob=0.4), random_theta(1)
    labels = np.random.default_rng(0).integers(0, N_CLASSES, problem.m)
    for pairwise in ("constant", "contrast"):
        scores = LocalScores(problem, theta, pairwise)
        for colour, nodes in enumerate(scores.colours):
            local = scores.of(labels, colour)
            for row, node in enumerate(nodes):
                values = []
                for p in range(N_CLASSES):
                    changed = labels.copy()
                    changed[node] = p
                    values.append(objective(problem, theta, changed, constrained=False, pairwise=pairwise))
                np.testing.assert_allclose(local[row] - local[row].mean(), np.array(values) - np.mean(values))


# ----------------------------------------------------------------------------- every method
@pytest.mark.parametrize("method", BASELINES)
@pytest.mark.parametrize("pairwise", ("constant", "contrast"))
def test_solutions_are_valid(method, pairwise):
    problem = tiny_problem(30, seed=5, edge_prob=0.2, group=np.repeat(np.arange(10), 3))
    theta = random_theta(5)
    solution = solve(problem, theta, method, pairwise=pairwise)
    assert solution.labels.shape == (problem.m,)
    assert solution.labels.min() >= 0 and solution.labels.max() < N_CLASSES
    assert solution.mu.shape == (problem.m, N_CLASSES)
    np.testing.assert_allclose(solution.mu.sum(1), 1.0)
    assert np.array_equal(solution.mu.argmax(1), solution.labels) or method == "lbp"
    assert solution.objective == pytest.approx(objective(problem, theta, solution.labels, constrained=False, pairwise=pairwise))
    assert solution.iterations >= 1
    unary_only = objective(problem, theta, (problem.unary * theta[:7]).argmax(1), constrained=False, pairwise=pairwise)
    assert solution.objective >= unary_only - 1e-9


@pytest.mark.parametrize("method", BASELINES)
def test_methods_reach_close_to_the_exact_optimum(method):
    ratios = []
    for seed in range(6):
        problem, theta = tiny_problem(6, seed=seed), moderate_theta(seed)
        pairwise = ("constant", "contrast")[seed % 2]
        best, _ = optimum(problem, theta, pairwise)
        found = solve(problem, theta, method, pairwise=pairwise).objective
        assert found <= best + 1e-9
        ratios.append(found / best)
    assert min(ratios) > 0.8, ratios
    assert np.mean(ratios) > 0.95, ratios


@pytest.mark.parametrize("option", [("icm", {"max_iter": -1}), ("mcmc", {"sweeps": 0}), ("mcmc", {"T0": 0.1, "T_end": 1.0}),
                                    ("lbp", {"damping": 1.0}), ("lbp", {"tol": 0}), ("hop", {"truncation": 0.5}),
                                    ("hop", {"gamma_max": -1.0}), ("hop", {"max_cycles": 0})])
def test_bad_options_are_named(option):
    method, options = option
    with pytest.raises(ValueError, match=next(iter(options))):
        solve(tiny_problem(4), np.ones(21), method, **options)


# ----------------------------------------------------------------------------- ICM
@pytest.mark.parametrize("pairwise", ("constant", "contrast"))
def test_icm_never_decreases_the_objective_and_ends_at_a_local_optimum(pairwise):
    problem, theta = tiny_problem(60, seed=7, edge_prob=0.1), random_theta(7, -0.5, 2.0)
    values = [icm(problem, theta, pairwise, max_iter=k).objective for k in range(8)]
    assert np.all(np.diff(values) >= -1e-9), values
    final = icm(problem, theta, pairwise)
    assert final.converged
    for node in range(problem.m):
        for p in range(N_CLASSES):
            changed = final.labels.copy()
            changed[node] = p
            assert objective(problem, theta, changed, constrained=False, pairwise=pairwise) <= final.objective + 1e-9


# ----------------------------------------------------------------------------- MCMC
def test_mcmc_is_deterministic_for_a_seed():
    problem, theta = tiny_problem(40, seed=2, edge_prob=0.15), random_theta(2)
    first = solve(problem, theta, "mcmc", sweeps=20, seed=11)
    second = solve(problem, theta, "mcmc", sweeps=20, seed=11)
    assert np.array_equal(first.labels, second.labels) and first.objective == second.objective
    others = {tuple(solve(problem, theta, "mcmc", sweeps=3, T0=0.5, T_end=0.5, seed=s).labels) for s in range(4)}
    assert len(others) > 1  # warm chains of different seeds wander apart


def test_mcmc_finds_the_optimum_of_tiny_problems():
    for seed in range(4):
        problem, theta = tiny_problem(6, seed=seed), random_theta(seed)
        best, _ = optimum(problem, theta, "contrast")
        assert solve(problem, theta, "mcmc", pairwise="contrast", sweeps=300, T0=1.0, seed=seed).objective == pytest.approx(best)


# ----------------------------------------------------------------------------- LBP
@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("damping", (0.0, 0.5))
def test_lbp_is_exact_on_trees(seed, damping):
    rng = np.random.default_rng(seed)
    m = 6
    parent = [rng.integers(0, k) for k in range(1, m)]
    edges = np.sort(np.array([[p, k] for k, p in zip(range(1, m), parent)]), axis=1)
    problem = tiny_problem(m, seed=seed, edges=edges)
    theta = random_theta(seed, -1.0, 2.0)  # mixed signs: any table, not only attractive ones
    best, labels = optimum(problem, theta, "contrast")
    solution = solve(problem, theta, "lbp", pairwise="contrast", damping=damping, max_iter=500, tol=1e-10)
    assert solution.converged
    assert np.array_equal(solution.labels, labels)
    # max-marginals on a tree: the belief of each label is the best objective with the node fixed to it
    labellings = all_labellings(m)
    values = enumerate_objectives(problem, theta, "contrast", labellings)
    node = 3
    max_marginal = np.array([values[labellings[:, node] == p].max() for p in range(N_CLASSES)])
    expected = np.exp(max_marginal - max_marginal.max())
    np.testing.assert_allclose(solution.mu[node], expected / expected.sum(), rtol=1e-6)


# ----------------------------------------------------------------------------- α-expansion and HOP
def brute_force_move(problem, theta, labels, alpha, pairwise, cliques):
    """The minimum energy over all 2^m expansion moves (no bound, the true energy)."""
    best = None
    for t in itertools.product((False, True), repeat=problem.m):
        value = energy(problem, theta, np.where(t, alpha, labels), pairwise, cliques)
        best = value if best is None else min(best, value)
    return best


@pytest.mark.parametrize("seed", range(4))
def test_one_expansion_move_with_robust_pn_cliques_is_optimal(seed):
    rng = np.random.default_rng(seed)
    group = np.array([0, 0, 0, 0, 0, 1, 1, 1, 1, -1])
    problem = tiny_problem(10, seed=seed, edge_prob=0.3, group=group)
    theta = potts_theta(rng.uniform(0.2, 1.0))  # Potts: every expansion move is submodular, the cut is exact
    cliques = RobustPn(problem.group, truncation=0.3, gamma_max=rng.uniform(0.5, 3.0))
    labels = rng.integers(0, 3, problem.m)
    labels[:4] = 1  # a dominant label in clique 0
    for alpha in range(3):
        moved = expansion_move(problem, theta, labels, alpha, "constant", cliques)
        assert energy(problem, theta, moved, "constant", cliques) == pytest.approx(
            brute_force_move(problem, theta, labels, alpha, "constant", cliques))


def test_robust_pn_penalty_follows_its_definition():
    group = np.array([0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 1, -1])
    cliques = RobustPn(group, truncation=0.3, gamma_max=2.0)  # clique 0: γ = 20, Q = 3; clique 1: γ = 4, Q = 0.6
    labels = np.zeros(13, int)
    assert cliques.penalty(labels) == 0.0
    labels[:2] = 4                                   # 2 of 10 disagree: 20/3 · 2
    assert cliques.penalty(labels) == pytest.approx(40 / 3)
    labels[:5] = [1, 2, 3, 4, 5]                     # 5 disagree ≥ Q: truncated at γ
    assert cliques.penalty(labels) == pytest.approx(20.0)
    labels[11] = 3                                   # clique 1 split: min(4, 4/0.6 · 1) = 4
    labels[12] = 6                                   # unconstrained node: free
    assert cliques.penalty(labels) == pytest.approx(24.0)


@pytest.mark.parametrize("seed", range(5))
def test_alpha_expansion_is_a_local_optimum_close_to_exact_on_potts(seed):
    problem, theta = tiny_problem(6, seed=seed), potts_theta(0.3 + 0.1 * seed)
    solution = alpha_expansion(problem, theta, "constant")
    current = energy(problem, theta, solution.labels, "constant")
    for alpha in range(N_CLASSES):  # no expansion move improves: checked over all 2^m moves
        assert brute_force_move(problem, theta, solution.labels, alpha, "constant", None) >= current - 1e-9
    best, _ = optimum(problem, theta, "constant")
    assert solution.objective == pytest.approx(best)


@pytest.mark.parametrize("pairwise", ("constant", "contrast"))
def test_expansion_energy_never_increases_with_non_submodular_terms(pairwise):
    problem = tiny_problem(40, seed=9, edge_prob=0.2, group=np.repeat(np.arange(8), 5))
    problem.dissim[:] = np.random.default_rng(0).uniform(0.8, 1.0, len(problem.dissim))  # diff > same: repulsive
    theta = random_theta(9, -1.0, 2.0)
    cliques = RobustPn(problem.group, truncation=0.2, gamma_max=0.5)
    labels = np.random.default_rng(1).integers(0, N_CLASSES, problem.m)
    values = [energy(problem, theta, labels, pairwise, cliques)]
    for alpha in list(range(N_CLASSES)) * 3:
        labels = expansion_move(problem, theta, labels, alpha, pairwise, cliques)
        values.append(energy(problem, theta, labels, pairwise, cliques))
    assert np.all(np.diff(values) <= 1e-9), values
    assert values[-1] < values[0]


@pytest.mark.parametrize("seed", range(4))
def test_hop_without_weight_is_plain_alpha_expansion(seed):
    problem = tiny_problem(30, seed=seed, edge_prob=0.2, group=np.repeat(np.arange(6), 5))
    theta = random_theta(seed)
    for pairwise in ("constant", "contrast"):
        hop = solve(problem, theta, "hop", pairwise=pairwise, gamma_max=0.0)
        plain = alpha_expansion(problem, theta, pairwise)
        assert np.array_equal(hop.labels, plain.labels)


def test_hop_with_a_huge_weight_reproduces_the_hard_constrained_optimum():
    group = np.array([0, 0, 0, 1, 1, -1])
    binding, ratios = 0, []
    for seed in range(12):
        problem = tiny_problem(6, seed=seed, group=group)
        rng = np.random.default_rng(seed)
        theta = np.concatenate([rng.uniform(0.5, 2.0, N_CLASSES), rng.uniform(0.02, 0.3, 2 * N_CLASSES)])
        for pairwise in ("constant", "contrast"):
            best, _ = optimum(problem, theta, pairwise, constrained=True)
            solution = solve(problem, theta, "hop", pairwise=pairwise, gamma_max=1e6)
            found = objective(problem, theta, solution.labels, constrained=True, pairwise=pairwise)
            if pairwise == "constant":  # attractive pairwise: every move is an exact cut
                assert found == pytest.approx(best)
                binding += optimum(problem, theta, pairwise)[0] > best + 1e-9
            else:  # repulsive edges make moves bounded, not exact: a local optimum, close
                ratios.append(found / best)
    assert binding >= 4  # the laser groups change the optimum in many of these problems
    assert min(ratios) > 0.95 and np.mean(ratios) > 0.98, ratios


def test_hop_on_random_problems_matches_exact_constrained():
    from cqp_env.crf import random_problem
    checked = 0
    for seed in range(6):
        problem = random_problem(12, seed=seed, segment_size=12)
        if problem.n_groups == 0:
            continue
        checked += 1
        theta = np.ones(21)
        best, _ = optimum(problem, theta, "constant", constrained=True)
        hop = solve(problem, theta, "hop", pairwise="constant", gamma_max=1e6)
        assert objective(problem, theta, hop.labels, constrained=True) == pytest.approx(best)
    assert checked >= 3


@pytest.mark.parametrize("method", BASELINES)
def test_baselines_improve_on_the_unaries_of_a_random_problem(method):
    from cqp_env.crf import random_problem
    problem, theta = random_problem(200, seed=3), np.ones(21)
    unary = solve(problem, theta, "unary", pairwise="contrast").objective
    solution = solve(problem, theta, method, pairwise="contrast")
    assert solution.objective > unary
