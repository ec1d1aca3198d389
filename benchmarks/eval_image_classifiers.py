"""Held-out quality of the shipped image classifiers: pLDA superpixel accuracy (size-weighted, per class)
and the foreground FCN's pixel precision/recall, on labelled frames of a source not used for training.

    nice -n 10 .venv/bin/python benchmarks/eval_image_classifiers.py --source 'synthetic:urban-traffic?frames=20&seed=7' --every 2
"""
from __future__ import annotations

import argparse

import numpy as np
from tqdm import tqdm

from cqp_env.core.classes import CLASS_NAMES, N_CLASSES, UNLABELLED
from cqp_env.perception.features import superpixel_features
from cqp_env.perception.fcn import ForegroundFCN
from cqp_env.perception.plda import PLDA
from cqp_env.perception.superpixels import slic_superpixels, superpixel_centroids, superpixel_majority, superpixel_sizes
from cqp_env.perception.training import FrameSelection, evaluate_fcn
from cqp_env.sources import open_source


def plda_confusion(model, frames):
    """Size-weighted confusion (truth × prediction) of pLDA argmax over superpixels with a majority label."""
    confusion = np.zeros((N_CLASSES, N_CLASSES))
    for frame in tqdm(frames, desc="pLDA evaluation", unit="frame"):
        superpixels, m = slic_superpixels(frame.image)
        centroids, size = superpixel_centroids(superpixels, m), superpixel_sizes(superpixels, m)
        predicted = model.predict(superpixel_features(frame.image, superpixels, m, centroids, size))
        truth, _ = superpixel_majority(frame.labels, superpixels, m, N_CLASSES, ignore=UNLABELLED)
        keep = truth >= 0
        np.add.at(confusion, (truth[keep], predicted[keep]), size[keep])
    return confusion


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--source", action="append", required=True, help="labelled held-out source spec (repeatable)")
    parser.add_argument("--every", type=int, default=1, help="use every K-th frame")
    args = parser.parse_args()
    frames = FrameSelection([open_source(spec) for spec in args.source], every=args.every)
    confusion = plda_confusion(PLDA.pretrained(), frames)
    accuracy = np.trace(confusion) / confusion.sum()
    share = confusion.sum(1) / confusion.sum()
    print(f"pLDA on {len(frames)} held-out frames: pixel-weighted superpixel accuracy {accuracy:.3f} "
          f"(majority-class baseline {share.max():.3f})")
    for k in range(N_CLASSES):
        precision = confusion[k, k] / max(confusion[:, k].sum(), 1)
        recall = confusion[k, k] / max(confusion[k].sum(), 1)
        print(f"  {CLASS_NAMES[k]:>18}: share {share[k]:.3f}  precision {precision:.3f}  recall {recall:.3f}")
    scores = evaluate_fcn(ForegroundFCN.pretrained(), frames)
    for class_id, score in scores.items():
        print(f"FCN {CLASS_NAMES[class_id]:>18}: precision {score['precision']:.3f}  recall {score['recall']:.3f}  "
              f"({score['support']} pixels)")


if __name__ == "__main__":
    main()
