"""The CRF's costs (docs/crf_baselines.md, docs/crf_core.md): each Table 3.2 solver on Figure 3.12's random
problems, and the loss gradient by the reverse pass against central differences."""
import numpy as np
import pytest

from cqp_env.crf import loss_and_grad, random_problem, solve
from cqp_env.crf.compare import METHODS, THESIS_SIZE, benchmark_problem

from conftest import reference

SIZES = (200, THESIS_SIZE)
THETA = np.ones(21)


@pytest.mark.parametrize("m", SIZES)
@pytest.mark.parametrize("method", [m for m in METHODS if m != "cqp+reduction"])
def test_solver(timed, method, m):
    """One solve at Θ = 1, contrast pairwise (Eq. 3.5), the problem's reduction built beforehand."""
    problem = benchmark_problem(m)
    solve(problem, THETA, method, pairwise="contrast")  # warm-up: the cached reduction, compiled loops
    timed.pedantic(solve, (problem, THETA, method), {"pairwise": "contrast"}, rounds=5 if m < 1000 else 3)


@pytest.mark.parametrize("gradient", ["autodiff", "fd"])
def test_loss_gradient(timed, gradient):
    """∇Θ of the loss at m = 1600, Θ = 1; central differences also as a ratio to the reverse pass in the same
    rounds."""
    problem = random_problem(THESIS_SIZE, seed=0)
    loss_and_grad(problem, THETA, "autodiff")
    if gradient == "autodiff":
        timed.pedantic(loss_and_grad, (problem, THETA, gradient), rounds=5)
        return
    setup, finish = reference(timed, "autodiff", lambda: loss_and_grad(problem, THETA, "autodiff"))
    timed.pedantic(loss_and_grad, (problem, THETA, gradient), setup=setup, rounds=3)
    finish()
