"""The laser-constrained CRF: problem data, potentials, the CQP solver, baselines and the self-supervised loss."""
from cqp_env.crf.model import objective, relaxed_objective
from cqp_env.crf.solve import METHODS, solve
from cqp_env.crf.cqp import RelaxedSolution, solve_relaxed
from cqp_env.crf.loss import LossWeights, loss, loss_and_grad
from cqp_env.crf.random_problem import random_problem
from cqp_env.core.problem import FrameProblem, ProblemError, Solution

__all__ = ["FrameProblem", "ProblemError", "Solution", "METHODS", "solve", "objective", "relaxed_objective",
           "RelaxedSolution", "solve_relaxed", "LossWeights", "loss", "loss_and_grad", "random_problem"]
