"""The self-supervised loss (Eq. 4.6–4.10) and its gradient: the hand-written adjoint held to torch autograd of
an independent full-space implementation, and to central finite differences."""
import numpy as np
import pytest
import torch

from cqp_env.core.classes import N_CLASSES
from cqp_env.crf import FrameProblem, LossWeights, loss, loss_and_grad, random_problem, solve
from cqp_env.crf.model import pairwise_potentials


@pytest.fixture(autouse=True, scope="module")
def single_thread_float64_torch():
    """Tiny tensors: intra-op threads only add contention on a shared machine. Restored afterwards."""
    threads, dtype = torch.get_num_threads(), torch.get_default_dtype()
    torch.set_num_threads(1)
    torch.set_default_dtype(torch.float64)
    yield
    torch.set_num_threads(threads)
    torch.set_default_dtype(dtype)


def node_map(group):
    """Z as a superpixel → reduced node index, built from the group ids alone."""
    free = group < 0
    node = group.copy()
    node[free] = group.max(initial=-1) + 1 + np.arange(free.sum())
    return node


def torch_loss(problem, theta, weights, pairwise, iterations, constrained):
    """Unrolled CQP in the FULL superpixel space (μ = Zμ_r, q = Zᵀ∇J(Zμ_r)) and the loss, by torch autograd."""
    theta = torch.tensor(theta, requires_grad=True)
    unary_w, on, off = theta[:7], theta[7:14], theta[14:]
    a = torch.diag(2 * on)
    b = off[:, None] + off[None, :] - torch.diag(2 * off)
    same, diff = (torch.tensor(x) for x in pairwise_potentials(problem, pairwise))
    node = node_map(problem.group) if constrained else np.arange(problem.m)
    z = torch.zeros(problem.m, node.max() + 1)
    z[np.arange(problem.m), node] = 1.0
    i, j = (torch.tensor(problem.edges[:, k]) for k in (0, 1))
    psi = torch.tensor(problem.unary) * unary_w
    reduced = z.T @ psi
    mu_r = reduced / reduced.sum(1, keepdim=True)
    for _ in range(iterations):
        mu = z @ mu_r
        grad = psi.clone()
        grad = grad.index_add(0, i, same[:, None] * (mu[j] @ a) + diff[:, None] * (mu[j] @ b))
        grad = grad.index_add(0, j, same[:, None] * (mu[i] @ a) + diff[:, None] * (mu[i] @ b))
        q = z.T @ grad
        mu_r = mu_r * q / (mu_r * q).sum(1, keepdim=True)
    mu = z @ mu_r
    lam, alpha = torch.tensor(weights.lam), torch.tensor(weights.alpha)
    has = np.flatnonzero(problem.agree >= 0)
    target = torch.nn.functional.one_hot(torch.tensor(problem.agree[has]), N_CLASSES).double()
    l_agree = (lam[problem.agree[has]] * ((mu[has] - target) ** 2).sum(1)).sum()
    l_differ = (alpha * torch.tensor(problem.differ, dtype=torch.float64) * mu ** 2).sum()
    l_laser = torch.zeros(())
    for g in range(problem.n_groups):
        members = np.flatnonzero(problem.group == g)
        l_laser = l_laser + ((mu[members[1:]] - mu[members[:-1]]) ** 2).sum()
    total = l_agree + l_differ + weights.lam_laser * l_laser + weights.reg * torch.exp(2 * theta).sum()
    total.backward()
    return float(total.detach()), theta.grad.numpy()


@pytest.mark.parametrize("pairwise", ["constant", "contrast"])
@pytest.mark.parametrize("constrained", [True, False])
def test_adjoint_matches_torch_autograd_and_finite_differences(pairwise, constrained):
    rng = np.random.default_rng(5)
    for seed in range(2):
        problem = random_problem(120, seed=seed, regions=5, segment_size=5)
        theta = rng.uniform(0.5, 1.5, 21)
        weights = LossWeights(reg=0.1)
        value, grad = loss_and_grad(problem, theta, "autodiff", weights, pairwise, iterations=10, constrained=constrained)
        ref_value, ref_grad = torch_loss(problem, theta, weights, pairwise, 10, constrained)
        fd_value, fd_grad = loss_and_grad(problem, theta, "fd", weights, pairwise, iterations=10,
                                          constrained=constrained, fd_step=1e-5)
        scale = np.abs(ref_grad).max()
        assert value == pytest.approx(ref_value, rel=1e-10) and fd_value == value
        np.testing.assert_allclose(grad, ref_grad, rtol=1e-6, atol=1e-9 * scale)
        np.testing.assert_allclose(grad, fd_grad, rtol=1e-4, atol=1e-5 * scale)


def test_gradient_with_negative_theta_matches_finite_differences():
    """Negative Θ activates the per-node shift of q; its (piecewise-linear) dependence on Θ is in the gradient."""
    problem = random_problem(150, seed=3)
    theta = np.ones(21)
    theta[[2, 9, 16, 20]] = [-0.3, -0.6, -0.4, 0.3]
    for constrained in (True, False):
        _, grad = loss_and_grad(problem, theta, "autodiff", iterations=15, constrained=constrained)
        _, fd = loss_and_grad(problem, theta, "fd", iterations=15, constrained=constrained, fd_step=1e-6)
        np.testing.assert_allclose(grad, fd, rtol=1e-4, atol=1e-5 * np.abs(fd).max())


def test_loss_is_scale_invariant_and_gradient_orthogonal_to_theta():
    problem = random_problem(200, seed=8)
    theta = np.random.default_rng(0).uniform(0.3, 2.0, 21)
    weights = LossWeights(reg=0.0)
    value, grad = loss_and_grad(problem, theta, weights=weights)
    assert loss(problem, 3.7 * theta, weights) == pytest.approx(value, rel=1e-12)
    assert abs(grad @ theta) < 1e-9 * np.linalg.norm(grad) * np.linalg.norm(theta)
    assert np.linalg.norm(grad) > 0


def test_laser_term_vanishes_under_constraints_and_acts_on_the_qp():
    problem = random_problem(300, seed=2)
    theta = np.ones(21)
    off, on = LossWeights(lam_laser=0.0), LossWeights(lam_laser=5.0)
    assert loss(problem, theta, off) == pytest.approx(loss(problem, theta, on), rel=1e-12)
    assert loss(problem, theta, on, constrained=False) > loss(problem, theta, off, constrained=False)


def test_loss_sums_over_problems_with_one_regulariser():
    problems = [random_problem(80, seed=s) for s in range(3)]
    theta = np.ones(21)
    weights = LossWeights(reg=0.5)
    regulariser = 0.5 * np.exp(2 * theta).sum()
    singles = [loss(p, theta, weights) - regulariser for p in problems]
    assert loss(problems, theta, weights) == pytest.approx(sum(singles) + regulariser, rel=1e-12)
    grads = [loss_and_grad(p, theta, weights=weights)[1] for p in problems]
    total = loss_and_grad(problems, theta, weights=weights)[1]
    reg_grad = 2 * 0.5 * np.exp(2 * theta)
    np.testing.assert_allclose(total, sum(g - reg_grad for g in grads) + reg_grad, rtol=1e-10)


def test_adagrad_on_the_loss_undoes_a_unary_bias():
    """Problem-level drift: a +1.5 logit bias on vegetation is what θ^unary can undo. ADAGRAD (η = 0.037,
    Eq. 4.11/4.12) on the self-supervised loss (Table 4.1 weights, reg = 1) must recover accuracy."""
    bias = [0, 0, 1.5, 0, 0, 0, 0]
    problems = [random_problem(1600, seed=s, bias=bias) for s in range(3)]

    def accuracy(theta):
        return np.mean([(solve(p, theta).labels == p.gt).mean() for p in problems])

    theta, accumulated = np.ones(21), np.zeros(21)
    start_loss, start_accuracy = loss(problems, theta), accuracy(theta)
    for step in range(24):
        _, grad = loss_and_grad(problems[step % 3], theta)
        accumulated += grad * grad
        theta = theta - 0.037 * grad / np.sqrt(accumulated)
    print(f"biased problems: accuracy {start_accuracy:.3f} → {accuracy(theta):.3f}, "
          f"loss {start_loss:.1f} → {loss(problems, theta):.1f}, θ_unary[vegetation] {theta[2]:.3f}")
    assert loss(problems, theta) < start_loss
    assert accuracy(theta) > start_accuracy + 0.05
    assert theta[2] < 1.0  # the vegetation unary weight went down


def test_loss_weights_defaults_are_table_4_1_and_validated():
    weights = LossWeights()
    assert weights.alpha == (0.47, 8.00, 0.0, 0.0, 0.20, 0.30, 0.0)
    assert weights.lam == (1.50, 0.47, 0.50, 0.75, 0.50, 3.00, 0.0)
    assert weights.lam_laser == 2.0
    with pytest.raises(ValueError, match="alpha"):
        LossWeights(alpha=(1, 2, 3))
    with pytest.raises(ValueError, match="lam"):
        LossWeights(lam=(1, 1, 1, 1, 1, -1, 0))
    with pytest.raises(ValueError, match="reg"):
        LossWeights(reg=float("nan"))
    with pytest.raises(ValueError, match="unknown keys.*lambda_l"):
        LossWeights.from_mapping({"lambda_l": 2})
    assert LossWeights.from_mapping({"lam_laser": 1.5}).lam_laser == 1.5


def test_bad_arguments_are_named():
    problem = random_problem(30, seed=0)
    with pytest.raises(ValueError, match="gradient"):
        loss_and_grad(problem, np.ones(21), gradient="torch")
    with pytest.raises(ValueError, match="iterations"):
        loss(problem, np.ones(21), iterations=0)
    with pytest.raises(ValueError, match="fd_step"):
        loss_and_grad(problem, np.ones(21), gradient="fd", fd_step=0)
    with pytest.raises(TypeError, match=r"problems\[1\]"):
        loss([problem, "frame.npz"], np.ones(21))
    with pytest.raises(ValueError, match="theta"):
        loss(problem, np.full(21, np.nan))


def test_gradient_with_a_stuck_node_matches_finite_differences():
    """A superpixel with zero unaries and no edges has q = 0: it keeps its μ, and the reverse pass passes through."""
    base = random_problem(60, seed=1, coverage=0.0)
    unary = base.unary.copy()
    unary[0] = 0.0
    keep = (base.edges != 0).all(axis=1)
    agree = base.agree.copy()
    agree[0] = 2
    problem = FrameProblem(unary=unary, edges=base.edges[keep], dissim=base.dissim[keep], group=base.group,
                           laser_hit=base.laser_hit, on_ground=base.on_ground, fcn=base.fcn, plda=base.plda,
                           agree=agree, differ=base.differ, gt=base.gt, size=base.size)
    theta = np.random.default_rng(3).uniform(0.5, 1.5, 21)
    _, grad = loss_and_grad(problem, theta, iterations=8)
    _, fd = loss_and_grad(problem, theta, "fd", iterations=8)
    np.testing.assert_allclose(grad, fd, rtol=1e-4, atol=1e-5 * np.abs(fd).max())
