"""Which foreground FCN real frames should use: leave-one-sequence-out on the 24 training frames of kitti_unizg.

For each of the sequences 00, 05 and 08: a pLDA and a foreground FCN are fitted on the frames of the other two
(`train_plda`, `train_fcn`), and the held-out sequence's frames are labelled three ways — the fused unary of
Eq. 4.1 with the FCN fitted on the fold, with the shipped simulator FCN, and the pLDA alone (no FCN) — painted
back to pixels and scored on the labelled pixels (pooled over the sequence's 8 frames). Also scored: the FCN's
own pixel map (foreground classes against the rest). The choice is made on vehicles (pedestrians/cyclists are
0.3 % of the pixels; a fold with fewer than MIN_PERSON_PIXELS of them is flagged too few to judge). No test frame
is read. FCN training is kept small (one torch thread; --epochs), and its checkpoints let a rerun resume.

    PYTHONPATH=. python benchmarks/real_fcn_loso.py --source kitti:../shared/data/kitti_unizg/train \
        --out results/real_fcn_loso
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from cqp_env.classes import CLASS_NAMES, PEDESTRIAN, VEHICLE
from cqp_env.metrics import confusion_matrix, frame_confusion, scores, student_interval
from cqp_env.perception.fcn import ForegroundFCN, superpixel_vote
from cqp_env.perception.pipeline import PerceptionModels, PerceptionSettings, model_sets, prepare_frame
from cqp_env.perception.training import collect_plda_samples, fcn_targets, fcn_training_data, train_fcn
from cqp_env.perception.plda import PLDA
from cqp_env.perception.unary import fuse_unaries
from cqp_env.sources import open_source
from cqp_env.storage import write_text_atomic

FOREGROUND = (VEHICLE, PEDESTRIAN)
MIN_PERSON_PIXELS = 3000  # "a few thousand": fewer pedestrian/cyclist pixels in a fold are too few to judge by
VARIANTS = ("real FCN", "simulator FCN", "no FCN")


def fcn_pixel_scores(fcn, frames) -> dict:
    """Pixel precision, recall, F1 and support of an FCN's vehicle and pedestrian maps on labelled frames."""
    confusion = np.zeros((7, 7))
    for frame in frames:
        truth = fcn_targets(frame.labels)  # 0 background, 1 pedestrian, 2 vehicle, 255 unlabelled
        keep = truth != 255
        as_class = np.array([6, PEDESTRIAN, VEHICLE])  # background counted as "unknown": only foreground is read
        predicted = fcn.predict(frame.image)
        predicted = np.where(predicted < 0, 6, predicted)
        confusion += confusion_matrix(as_class[truth[keep]], predicted[keep])
    figures = scores(confusion)
    return {CLASS_NAMES[k]: {"precision": figures[f"precision[{CLASS_NAMES[k]}]"], "recall": figures[f"recall[{CLASS_NAMES[k]}]"],
                             "f1": figures[f"f1[{CLASS_NAMES[k]}]"], "support": int(confusion[k].sum())}
            for k in FOREGROUND}


def fold(source, held: str, out: Path, epochs: int, settings: PerceptionSettings) -> dict:
    """Fit on the sequences other than `held`, score the three unaries and the two FCNs on `held`'s frames."""
    train = [source.frame(i) for i, name in enumerate(source.names) if not name.startswith(f"{held}_")]
    test = [source.frame(i) for i, name in enumerate(source.names) if name.startswith(f"{held}_")]
    X, y = collect_plda_samples(train, cache_dir=out / "cache", progress=False)
    plda = PLDA().fit(X, y)
    images, targets = fcn_training_data(train, cache_dir=out / "cache", progress=False)
    real_fcn = train_fcn(images, targets, epochs=epochs, checkpoint=out / f"fcn-without-{held}.npz", progress=False)
    real_fcn.save(out / f"fcn-without-{held}-final.npz")
    fcns = {"real FCN": real_fcn, "simulator FCN": ForegroundFCN.load(model_sets()["simulated"]["FCN"])}
    confusions = {variant: np.zeros((7, 7)) for variant in VARIANTS}
    for frame in test:
        problem = prepare_frame(frame, settings, PerceptionModels(plda, None, "fold"))
        confusions["no FCN"] += frame_confusion(problem, problem.plda.argmax(1), frame.labels)
        for variant, fcn in fcns.items():
            vote = superpixel_vote(fcn.predict(frame.image), problem.superpixels, problem.m, settings.fcn_min_share)
            confusions[variant] += frame_confusion(problem, fuse_unaries(problem.plda, vote).argmax(1), frame.labels)
    persons = int(sum((frame.labels == PEDESTRIAN).sum() for frame in test))
    unaries = {}
    for variant, confusion in confusions.items():
        figures = scores(confusion)
        unaries[variant] = {"macro_f1": figures["macro_f1"], "accuracy": figures["accuracy"],
                            **{CLASS_NAMES[k]: figures[f"f1[{CLASS_NAMES[k]}]"] for k in FOREGROUND}}
    return {"held_out": held, "train_frames": len(train), "test_frames": len(test), "person_pixels": persons,
            "persons_too_few": persons < MIN_PERSON_PIXELS, "vehicle_pixels": int(sum((f.labels == VEHICLE).sum() for f in test)),
            "unary_f1": unaries, "fcn_pixels": {variant: fcn_pixel_scores(fcn, test) for variant, fcn in fcns.items()}}


def report(folds: list) -> str:
    """Markdown: per fold, the unaries' F1 on vehicles and persons and macro F1, the FCN maps' own F1."""
    lines = ["| held out | person px | unary F1 vehicle: real FCN / sim FCN / none | unary F1 person: real / sim / none "
             "| macro F1: real / sim / none | FCN map F1 vehicle: real / sim | FCN map F1 person: real / sim |",
             "|---|---|---|---|---|---|---|"]
    for f in folds:
        u, m = f["unary_f1"], f["fcn_pixels"]
        flag = " (too few)" if f["persons_too_few"] else ""
        lines.append(f"| {f['held_out']} | {f['person_pixels']}{flag} | "
                     + " / ".join(f"{u[v]['vehicle']:.3f}" for v in VARIANTS) + " | "
                     + " / ".join(f"{u[v]['pedestrian_cyclist']:.3f}" for v in VARIANTS) + flag + " | "
                     + " / ".join(f"{u[v]['macro_f1']:.3f}" for v in VARIANTS) + " | "
                     + " / ".join(f"{m[v]['vehicle']['f1']:.3f}" for v in VARIANTS[:2]) + " | "
                     + " / ".join(f"{m[v]['pedestrian_cyclist']['f1']:.3f}" for v in VARIANTS[:2]) + flag + " |")
    lines.append("")
    for variant in VARIANTS:
        vehicle = student_interval([f["unary_f1"][variant]["vehicle"] for f in folds])
        macro = student_interval([f["unary_f1"][variant]["macro_f1"] for f in folds])
        lines.append(f"- {variant}: unary vehicle F1 {vehicle[0]:.3f} ± {vehicle[1]:.3f}, macro F1 {macro[0]:.3f} ± "
                     f"{macro[1]:.3f} (mean ± 95 % t over the n = {len(folds)} folds)")
    best = max(VARIANTS, key=lambda v: np.mean([f["unary_f1"][v]["vehicle"] for f in folds]))
    lines.append(f"- best on vehicles (mean unary F1 over the folds): **{best}**")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--source", default="kitti:../shared/data/kitti_unizg/train", help="labelled training frames")
    parser.add_argument("--out", default="results/real_fcn_loso")
    parser.add_argument("--epochs", type=int, default=60, help="FCN epochs per fold (default 60)")
    parser.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)
    source, out = open_source(args.source), Path(args.out)
    sequences = sorted({name.split("_")[0] for name in source.names})
    folds = []
    for held in sequences:
        folds.append(fold(source, held, out, args.epochs, PerceptionSettings()))
        print(f"held out {held}: {json.dumps(folds[-1]['unary_f1'])}", flush=True)
    write_text_atomic(out / "real_fcn_loso.json", json.dumps({"source": args.source, "epochs": args.epochs,
                                                              "folds": folds}, indent=1))
    markdown = report(folds)
    write_text_atomic(out / "real_fcn_loso.md", markdown)
    print(markdown)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
