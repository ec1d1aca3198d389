"""The statistics that set the simulated world beside real KITTI (the world-versus-KITTI instrument): class shares,
pLDA scores, error locality, the CRF's effect and the laser's coverage, all on one scoring unit — superpixels
weighted by size against their majority ground truth (FrameProblem.gt, .size) — for real and simulated frames alike.

Per frame `frame_statistics` keeps what is needed; `population_row` turns a list of them into one table row of
means ± the Student-t 95 % interval over frames. The CRF is QP (no laser) on the pLDA posteriors with the
contrast-sensitive pairwise term of Chapter 3, unit unary weights and one common pairwise weight.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cqp_env.classes import CLASS_NAMES, N_CLASSES
from cqp_env.metrics import confusion_matrix, scores, student_interval
from cqp_env.reproduce.grid import GRID, best_weight
from cqp_env.reproduce.inference import PAIRWISE, theta_for
from cqp_env.reproduce.worlds import plda_problem

PLDA_KEYS = {"plda_f1": "macro_f1", "plda_f1_thesis": "macro_f1_thesis", "plda_accuracy": "accuracy"}
LASER_KEYS = ("laser_hits", "group_area", "group_purity")


def neighbour_vote(problem, labels) -> np.ndarray:
    """Per superpixel, the class of the largest summed size among its graph neighbours' `labels` (its own label
    when it has no neighbour; ties go to the lower class id)."""
    labels = np.asarray(labels, dtype=np.int64)
    votes = np.zeros((problem.m, N_CLASSES))
    i, j = problem.edges[:, 0], problem.edges[:, 1]
    np.add.at(votes, (i, labels[j]), problem.size[j])
    np.add.at(votes, (j, labels[i]), problem.size[i])
    vote = votes.argmax(1)
    alone = votes.sum(1) == 0
    vote[alone] = labels[alone]
    return vote


def error_locality(problem, labels) -> float:
    """The share of the labelled area `labels` get wrong that the neighbour vote gets right (NaN without errors):
    high when errors are isolated superpixels among right ones, low when they come in whole regions."""
    known = problem.gt >= 0
    wrong = known & (labels != problem.gt)
    area = problem.size[wrong].sum()
    if area == 0:
        return float("nan")
    fixed = wrong & (neighbour_vote(problem, labels) == problem.gt)
    return float(problem.size[fixed].sum() / area)


def frame_scores(problem, labels) -> dict:
    """metrics.scores of a labelling on the frame's labelled superpixels, weighted by size (empty without truth)."""
    known = problem.gt >= 0
    return scores(confusion_matrix(problem.gt[known], labels[known], problem.size[known])) if known.any() else {}


def qp_labels(problem, weight: float) -> np.ndarray:
    """QP's labels (Zhang et al.'s relaxation, no laser) on the pLDA unaries at unary weight 1, pairwise `weight`."""
    from cqp_env.crf import solve  # noqa: PLC0415

    return solve(plda_problem(problem), theta_for(weight), "qp", pairwise=PAIRWISE).labels


def laser_statistics(problem) -> dict:
    """Share of superpixels with a laser hit, share of the area in laser groups, and the groups' purity: the share
    of their labelled area that carries its group's majority class (NaN without labelled group members)."""
    in_group = problem.group >= 0
    labelled = in_group & (problem.gt >= 0)
    purity = float("nan")
    if labelled.any():
        groups, index = np.unique(problem.group[labelled], return_inverse=True)
        area = np.zeros((len(groups), N_CLASSES))
        np.add.at(area, (index, problem.gt[labelled]), problem.size[labelled])
        purity = float(area.max(1).sum() / area.sum())
    return {"laser_hits": float(np.mean(problem.laser_hit)),
            "group_area": float(problem.size[in_group].sum() / problem.size.sum()), "group_purity": purity}


def frame_statistics(problem, weights=GRID, laser: bool = True) -> dict:
    """One frame's figures: class shares, pLDA scores, error locality, QP's macro F1 and accuracy at every weight of
    `weights` (1 always among them) and the unary's — NaN and no QP for a frame without ground truth — and
    (`laser`) the laser statistics (NaN otherwise)."""
    record = {"class_shares": [float("nan")] * N_CLASSES, **dict.fromkeys(PLDA_KEYS, float("nan")),
              "error_locality": float("nan"), "qp": {}}  # what a frame without ground truth keeps
    known = problem.gt >= 0
    if known.any():
        unary = problem.plda.argmax(1)
        plda = frame_scores(problem, unary)
        shares = np.bincount(problem.gt[known], weights=problem.size[known], minlength=N_CLASSES) / problem.size[known].sum()
        record.update({"class_shares": shares.tolist(), **{k: plda[v] for k, v in PLDA_KEYS.items()},
                       "error_locality": error_locality(problem, unary)})
        for weight in sorted(set(weights) | {1.0}):
            qp = frame_scores(problem, qp_labels(problem, weight))
            record["qp"][f"{weight:g}"] = {"f1": qp["macro_f1"], "accuracy": qp["accuracy"]}
    record.update(laser_statistics(problem) if laser else dict.fromkeys(LASER_KEYS, float("nan")))
    return record


def interval(values) -> dict:
    """{"mean", "interval", "n"} over the finite values (Student-t 95 %; None when there are none)."""
    finite = [float(v) for v in values if v is not None and np.isfinite(v)]
    mean, half = student_interval(finite) if finite else (None, None)
    return {"mean": mean, "interval": half, "n": len(finite)}


def crf_effect(records, weight: float) -> dict:
    """QP − unary per frame at `weight`: macro F1 and pixel (size-weighted superpixel) accuracy, over frames."""
    key, scored = f"{weight:g}", [r for r in records if r["qp"]]
    return {"f1": interval([r["qp"][key]["f1"] - r["plda_f1"] for r in scored]),
            "accuracy": interval([r["qp"][key]["accuracy"] - r["plda_accuracy"] for r in scored])}


def chosen_weight(records) -> float | None:
    """The pairwise weight of the highest mean QP macro F1 over the records with ground truth (ties nearest unit Θ,
    grid.best_weight); None when no record has any."""
    scored = [r for r in records if r["qp"]]
    if not scored:
        return None
    return best_weight({float(w): [r["qp"][w]["f1"] for r in scored] for w in scored[0]["qp"]})


@dataclass(frozen=True)
class Population:
    """A set of frames measured together: a name, where they come from (sources, seeds) and their records."""

    name: str
    about: str
    records: list


def population_row(population: Population, weight: float | None = None) -> dict:
    """A table row of the population: every statistic's mean ± 95 % over its frames. The CRF's effect is at unit
    Θ and at `weight` (default: the population's own best QP weight — give the training frames' weight for
    frames on which nothing may be chosen)."""
    records = population.records
    if not records:
        raise ValueError(f"population {population.name!r}: no frames")
    searched = weight is None
    weight = chosen_weight(records) if searched else float(weight)
    if weight is None:  # no frame with ground truth: the CRF's effect is undefined, shown at unit Θ as empty
        weight = 1.0
    shares = np.array([r["class_shares"] for r in records])
    row = {"name": population.name, "about": population.about, "frames": len(records),
           "class_shares": {name: interval(shares[:, k]) for k, name in enumerate(CLASS_NAMES)},
           **{k: interval([r[k] for r in records]) for k in (*PLDA_KEYS, "error_locality", *LASER_KEYS)},
           "crf_unit": crf_effect(records, 1.0), "crf_best": crf_effect(records, weight),
           "best_weight": weight, "best_weight_from": "these frames" if searched else "given"}
    return row
