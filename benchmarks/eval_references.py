"""How good are the laser constraints and the self-supervised reference labels (Eq. 4.6/4.7)? Measured
against the simulated world's ground truth: which superpixels get a reference label, how often it is
right (per class), laser-group purity, ground-plane and cluster quality per point, pLDA argmax vs chance.

    nice -n 10 .venv/bin/python benchmarks/eval_references.py                          # 3 profiles × 4 frames
    nice -n 10 .venv/bin/python benchmarks/eval_references.py --source 'synthetic:rural?frames=40&seed=3' --every 10
"""
from __future__ import annotations

import argparse

import numpy as np
from tqdm import tqdm

from cqp_env.core.classes import CLASS_NAMES, GROUND, N_CLASSES, PEDESTRIAN, SKY, VEHICLE
from cqp_env.perception.pipeline import PerceptionModels, PerceptionSettings, laser_constraints, prepare_frame
from cqp_env.sources import open_source

DEFAULT_SOURCES = ("synthetic:urban-traffic?frames=16&seed=7", "synthetic:pedestrian-zone?frames=16&seed=7",
                   "synthetic:residential?frames=16&seed=7")
DIFFER_CLASSES = (PEDESTRIAN, GROUND, SKY, VEHICLE)


class Tally:
    """Counts accumulated over frames."""

    def __init__(self):
        self.agree = np.zeros((N_CLASSES, N_CLASSES))  # reference label × ground truth, superpixels
        self.differ_n = np.zeros(N_CLASSES)
        self.differ_right = np.zeros(N_CLASSES)
        self.labelled = 0
        self.group_weights = []  # per group: size-weighted class histogram
        self.constrained = 0
        self.on_ground = np.zeros(N_CLASSES)
        self.plda = np.zeros((N_CLASSES, N_CLASSES))  # truth × argmax, pixel-weighted
        self.fcn = np.zeros((N_CLASSES, N_CLASSES))  # FCN vote × truth, superpixels
        self.points = {"ground_tp": 0, "ground_fp": 0, "ground_fn": 0, "clustered": 0, "cluster_majority": 0}

    def add(self, problem, laser, point_labels):
        gt, labelled = problem.gt, problem.gt >= 0
        self.labelled += labelled.sum()
        ref = (problem.agree >= 0) & labelled
        np.add.at(self.agree, (problem.agree[ref], gt[ref]), 1)
        for p in DIFFER_CLASSES:
            members = problem.differ[:, p] & labelled
            self.differ_n[p] += members.sum()
            self.differ_right[p] += (gt[members] != p).sum()
        keep = (problem.group >= 0) & labelled
        self.constrained += keep.sum()
        weights = np.zeros((problem.n_groups, N_CLASSES))
        np.add.at(weights, (problem.group[keep], gt[keep]), problem.size[keep])
        self.group_weights.append(weights)
        np.add.at(self.on_ground, gt[problem.on_ground & labelled], 1)
        np.add.at(self.plda, (gt[labelled], problem.plda.argmax(1)[labelled]), problem.size[labelled])
        voted = (problem.fcn >= 0) & labelled
        np.add.at(self.fcn, (problem.fcn[voted], gt[voted]), 1)
        if point_labels is not None:
            labels = point_labels  # one class per point of laser.points (the scan within max_range)
            on_plane, is_ground = laser.plane.inliers, labels == GROUND
            self.points["ground_tp"] += (on_plane & is_ground).sum()
            self.points["ground_fp"] += (on_plane & ~is_ground).sum()
            self.points["ground_fn"] += (~on_plane & is_ground).sum()
            clustered = laser.cluster >= 0
            counts = np.zeros((laser.cluster.max(initial=-1) + 1, N_CLASSES))
            np.add.at(counts, (laser.cluster[clustered], labels[laser.projection.index][clustered]), 1)
            self.points["clustered"] += counts.sum()
            self.points["cluster_majority"] += counts.max(1).sum() if len(counts) else 0

    def report(self, frames):
        print(f"\n{frames} frames, {self.labelled} labelled superpixels")
        print("S_agree reference labels (Eq. 4.6): superpixels, share of all labelled ones, share right, mostly wrong as")
        for p in range(N_CLASSES - 1):
            n = self.agree[p].sum()
            if n == 0:
                print(f"  {CLASS_NAMES[p]:<20}{0:>7}")
                continue
            wrong = self.agree[p].copy()
            wrong[p] = 0
            worst = CLASS_NAMES[int(wrong.argmax())] if wrong.sum() else "-"
            print(f"  {CLASS_NAMES[p]:<20}{int(n):>7}{n / self.labelled:>8.1%}{self.agree[p, p] / n:>8.1%}   {worst}")
        n = self.agree.sum()
        print(f"  {'all':<20}{int(n):>7}{n / self.labelled:>8.1%}{np.trace(self.agree) / max(n, 1):>8.1%}")
        print("S_differ (Eq. 4.7, 'not p'): superpixels, share right")
        for p in DIFFER_CLASSES:
            print(f"  not {CLASS_NAMES[p]:<16}{int(self.differ_n[p]):>7}{self.differ_right[p] / max(self.differ_n[p], 1):>8.1%}")
        groups = np.vstack(self.group_weights) if self.group_weights else np.zeros((0, N_CLASSES))
        purity = groups.max(1).sum() / max(groups.sum(), 1)
        print(f"laser groups: {len(groups)} ({len(groups) / frames:.1f} per frame), {self.constrained / self.labelled:.1%} "
              f"of labelled superpixels constrained, size-weighted purity {purity:.1%}")
        print(f"on_ground superpixels that are ground: {self.on_ground[GROUND] / max(self.on_ground.sum(), 1):.1%} "
              f"of {int(self.on_ground.sum())}")
        pixels = self.plda.sum()
        print(f"pLDA argmax pixel accuracy {np.trace(self.plda) / pixels:.1%} vs chance: uniform {1 / N_CLASSES:.1%}, "
              f"always the commonest class {self.plda.sum(1).max() / pixels:.1%}")
        for c in (PEDESTRIAN, VEHICLE):
            n = self.fcn[c].sum()
            print(f"FCN vote {CLASS_NAMES[c]}: {int(n)} superpixels, {self.fcn[c, c] / max(n, 1):.1%} right")
        pt = self.points
        if pt["clustered"]:
            precision = pt["ground_tp"] / max(pt["ground_tp"] + pt["ground_fp"], 1)
            recall = pt["ground_tp"] / max(pt["ground_tp"] + pt["ground_fn"], 1)
            print(f"points: ground plane precision {precision:.1%}, recall {recall:.1%} (vs ground-labelled points); "
                  f"cluster purity {pt['cluster_majority'] / pt['clustered']:.1%} of {int(pt['clustered'])} clustered points")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--source", action="append", help="labelled source spec (repeatable; default: 3 profiles)")
    parser.add_argument("--every", type=int, default=4, help="use every K-th frame (default 4)")
    parser.add_argument("--plda"), parser.add_argument("--fcn")
    parser.add_argument("--no-fcn", action="store_true", help="leave the FCN out (S_1 and S_6 stay empty)")
    args = parser.parse_args()
    models, settings = PerceptionModels.load(args.plda, args.fcn, use_fcn=not args.no_fcn), PerceptionSettings()
    total = Tally()
    count = 0
    for spec in args.source or DEFAULT_SOURCES:
        source = open_source(spec)
        tally = Tally()
        positions = range(0, len(source), args.every)
        for i in tqdm(positions, desc=spec, unit="frame"):
            frame = source.frame(i)
            problem = prepare_frame(frame, settings, models)
            laser = laser_constraints(frame, problem.superpixels, problem.m, settings)
            in_range = np.linalg.norm(frame.points[:, :3], axis=1) <= settings.max_range
            labels = None if frame.point_labels is None else frame.point_labels[in_range]
            for t in (tally, total):
                t.add(problem, laser, labels)
        print(f"\n== {spec}")
        tally.report(len(positions))
        count += len(positions)
    print("\n== all sources")
    total.report(count)


if __name__ == "__main__":
    main()
