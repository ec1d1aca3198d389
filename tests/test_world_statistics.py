"""The world-versus-KITTI instrument's statistics held to computations written out here: the neighbour vote's error
locality by a loop over edges, the CRF's effect by a loop over classes, the laser's figures by a loop over groups."""
import numpy as np
import pytest

from cqp_env.crf import random_problem, solve
from cqp_env.reproduce.inference import theta_for
from cqp_env.reproduce.world_statistics import (Population, crf_effect, frame_statistics, laser_statistics,
                                                 population_row)
from cqp_env.reproduce.worlds import plda_problem


def _frame(seed=3, m=120):
    problem = random_problem(m, seed=seed)
    rng = np.random.default_rng(seed)
    problem.size = rng.integers(20, 400, problem.m)  # unequal sizes, so that the vote's weighting matters
    problem.gt[rng.random(problem.m) < 0.1] = -1     # some superpixels without ground truth
    return problem


def _locality_by_loop(problem):
    unary = problem.plda.argmax(1)
    votes = [dict() for _ in range(problem.m)]
    for i, j in problem.edges:
        votes[i][unary[j]] = votes[i].get(unary[j], 0) + problem.size[j]
        votes[j][unary[i]] = votes[j].get(unary[i], 0) + problem.size[i]
    wrong = fixed = 0.0
    for k in range(problem.m):
        if problem.gt[k] < 0 or unary[k] == problem.gt[k]:
            continue
        wrong += problem.size[k]
        if votes[k]:
            best = max(votes[k].values())
            if min(c for c, v in votes[k].items() if v == best) == problem.gt[k]:
                fixed += problem.size[k]
    return fixed / wrong


def _macro_by_loop(problem, labels):
    f1s, correct, total = [], 0.0, 0.0
    for c in range(6):  # the six classes other than unknown
        tp = fp = fn = 0.0
        for k in range(problem.m):
            if problem.gt[k] < 0:
                continue
            w = problem.size[k]
            tp += w * (labels[k] == c and problem.gt[k] == c)
            fp += w * (labels[k] == c and problem.gt[k] != c)
            fn += w * (labels[k] != c and problem.gt[k] == c)
        if tp + fp + fn > 0:
            f1s.append(2 * tp / (2 * tp + fp + fn))
    for k in range(problem.m):
        if problem.gt[k] >= 0:
            total += problem.size[k]
            correct += problem.size[k] * (labels[k] == problem.gt[k])
    return np.mean(f1s), correct / total


def test_error_locality_and_crf_effect_against_loops():
    problem = _frame()
    record = frame_statistics(problem, weights=(1.0, 0.25))
    assert record["error_locality"] == pytest.approx(_locality_by_loop(problem))
    assert 0 < record["error_locality"] < 1
    unary_f1, unary_acc = _macro_by_loop(problem, problem.plda.argmax(1))
    for weight in (1.0, 0.25):
        qp = solve(plda_problem(problem), theta_for(weight), "qp", pairwise="contrast").labels
        qp_f1, qp_acc = _macro_by_loop(problem, qp)
        effect = crf_effect([record], weight)
        assert effect["f1"]["mean"] == pytest.approx(qp_f1 - unary_f1)
        assert effect["accuracy"]["mean"] == pytest.approx(qp_acc - unary_acc)


def test_laser_statistics_against_loops():
    problem = _frame(seed=5)
    stats = laser_statistics(problem)
    assert stats["laser_hits"] == pytest.approx(sum(bool(h) for h in problem.laser_hit) / problem.m)
    assert stats["group_area"] == pytest.approx(sum(problem.size[k] for k in range(problem.m) if problem.group[k] >= 0)
                                                / problem.size.sum())
    majority = labelled = 0.0
    for g in set(problem.group[problem.group >= 0].tolist()):
        area = {}
        for k in range(problem.m):
            if problem.group[k] == g and problem.gt[k] >= 0:
                area[problem.gt[k]] = area.get(problem.gt[k], 0) + problem.size[k]
        if area:
            majority += max(area.values())
            labelled += sum(area.values())
    assert stats["group_purity"] == pytest.approx(majority / labelled)


def test_population_row_intervals_over_frames_and_a_given_weight():
    records = [frame_statistics(_frame(seed=s, m=60), weights=(1.0, 0.5)) for s in (1, 2, 3)]
    row = population_row(Population("test", "random problems", records))
    assert row["frames"] == 3 and row["plda_f1"]["n"] == 3
    assert row["plda_f1"]["mean"] == pytest.approx(np.mean([r["plda_f1"] for r in records]))
    assert row["best_weight"] in (1.0, 0.5) and row["best_weight_from"] == "these frames"
    given = population_row(Population("check", "", records), weight=0.5)
    assert given["best_weight"] == 0.5 and given["best_weight_from"] == "given"
    with pytest.raises(ValueError, match="no frames"):
        population_row(Population("empty", "", []))


class _Named:
    identity = "named"

    def __init__(self, names):
        self.names = names

    def __len__(self):
        return len(self.names)

    def frame(self, i):
        return self.names[i]


def test_leave_one_sequence_out_folds_and_frame_positions():
    from cqp_env.reproduce.calibration_frames import FramePositions, sequence_folds

    source = _Named(["00_000020", "00_000100", "05_000010", "08_000800", "08_000900"])
    folds = sequence_folds(source)
    assert folds == {"00": ([2, 3, 4], [0, 1]), "05": ([0, 1, 3, 4], [2]), "08": ([0, 1, 2], [3, 4])}
    for fit, score in folds.values():  # a fold never fits on a frame it scores
        assert not set(fit) & set(score) and sorted(fit + score) == list(range(5))
    subset = FramePositions(source, [3, 0])
    assert len(subset) == 2 and subset.frame(0) == "08_000800" and subset.identity == "named@3,0"
    with pytest.raises(ValueError, match="outside"):
        FramePositions(source, [5])
    with pytest.raises(ValueError, match="two or more sequences"):
        sequence_folds(_Named(["00_000001", "00_000002"]))
    with pytest.raises(ValueError, match="SS_FFFFFF"):
        sequence_folds(_Named(["frame_a", "00_000002"]))


def test_a_frame_without_ground_truth_keeps_only_its_laser_figures():
    problem = _frame(seed=7, m=60)
    problem.gt[:] = -1
    record = frame_statistics(problem, weights=(1.0,))
    assert np.isnan(record["plda_f1"]) and record["qp"] == {} and np.isnan(record["group_purity"])
    assert record["laser_hits"] == pytest.approx(np.mean(problem.laser_hit))
    row = population_row(Population("scans", "", [record]))
    assert row["crf_unit"]["f1"]["n"] == 0 and row["laser_hits"]["n"] == 1
