"""The shipped classifiers on the 19 real labelled KITTI test frames (docs/results/real_classifiers.md):
per class and macro precision, recall and F1, pixel accuracy, f1_thesis and the per-frame macro F1 of the pLDA
argmax (φ) and of the fused unary of Eq. 4.1 (ψ: pLDA with the set's FCN votes), painted back to pixels and pooled
over the frames. Nothing is fitted or chosen: the shipped models on frames they were not fitted on.
docs/kitti_real.md ("On the 19 test frames") reads its figures."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from cqp_env.core.classes import CLASS_NAMES
from cqp_env.core.metrics import MACRO_CLASSES, frame_confusion, scores, scoring_unit, student_interval
from cqp_env.perception.cache import load_prepared, prepare_source
from cqp_env.sources import open_source
from cqp_env.experiments.study import REPO

SUMMARY = "the shipped real and simulator pLDA and fused unary on the 19 real KITTI test frames, per class"
PAGE = "docs/results/real_classifiers.md"
SOURCE = f"kitti:{REPO.parent / 'shared' / 'data' / 'kitti_unizg' / 'test'}"
LABELLINGS = {"pLDA": lambda problem: problem.plda.argmax(1), "unary": lambda problem: problem.unary.argmax(1)}
# the real test frames are only reported on (the protocol: nothing is chosen on them); quick: the first two
PARAMETERS = {
    "full": {"frames": None, "models": ["real", "simulated"], "workers": 2},
    "quick": {"frames": 2, "models": ["real"], "workers": 1},
}


def run(parameters: dict, workdir: Path) -> dict:
    """{"parameters", "results": {model set: `evaluate`}} on the test frames (the first `frames` of them when
    given), prepared into workdir/cache."""
    p, workdir = parameters, Path(workdir)
    return {"parameters": p, "results": {model_set: evaluate(model_set, p["frames"], workdir / "cache" / model_set,
                                                             p["workers"]) for model_set in p["models"]}}


def evaluate(model_set: str, frames: int | None, cache: Path, workers: int) -> dict:
    """{labelling: scores of the pooled pixel confusion, with f1_thesis, the per-frame macro F1 as [mean, 95 % t
    half-width] and the scoring unit}, and the models' digest and the frame count."""
    source = open_source(SOURCE)
    paths = prepare_source(source, cache, frames=frames, model_set=model_set, workers=workers, progress=False)
    prepared = load_prepared(paths[0].parent)
    models = {key: os.path.relpath(value, REPO) if key != "set" else value
              for key, value in prepared.manifest["models"].items()}
    result = {"models": models, "frames": len(prepared)}
    for name, labelling in LABELLINGS.items():
        pooled, per_frame, units = np.zeros((7, 7)), [], set()
        for position, problem in enumerate(prepared):
            pixels = source.pixel_labels(position, problem.superpixels.shape)
            confusion = frame_confusion(problem, labelling(problem), pixels)
            units.add(scoring_unit(problem, pixels))
            pooled += confusion
            per_frame.append(scores(confusion)["macro_f1"])
        figures = scores(pooled)
        precision, recall = figures["macro_precision"], figures["macro_recall"]
        mean, half = student_interval(per_frame)
        result[name] = {**figures, "f1_thesis": 2 * precision * recall / (precision + recall),
                        "frame_macro_f1": [mean, half], "scored_on": sorted(units)}
    return result


def blocks(data: dict) -> dict:
    """One row per class and the macro, accuracy, f1_thesis and per-frame rows; one column per model set and
    labelling, each cell precision / recall / F1."""
    results = data["results"]
    columns = [(s, n) for s in results for n in LABELLINGS]
    cells = [{**results[s][n], "frames": results[s]["frames"]} for s, n in columns]
    head = " | ".join(f"{s} pLDA" if n == "pLDA" else f"{s} unary (pLDA + {s} FCN)" for s, n in columns)
    lines = [f"| class | {head} |", "|---" * (len(columns) + 1) + "|"]
    for k in MACRO_CLASSES:
        name = CLASS_NAMES[k]
        lines.append(f"| {name} | " + " | ".join(f"{c[f'precision[{name}]']:.3f} / {c[f'recall[{name}]']:.3f} / "
                                                f"{c[f'f1[{name}]']:.3f}" for c in cells) + " |")
    lines.append("| **macro** | " + " | ".join(f"{c['macro_precision']:.3f} / {c['macro_recall']:.3f} / "
                                              f"**{c['macro_f1']:.3f}**" for c in cells) + " |")
    lines.append("| pixel accuracy | " + " | ".join(f"{c['accuracy']:.3f}" for c in cells) + " |")
    lines.append("| f1_thesis (2·P̄·R̄/(P̄+R̄)) | " + " | ".join(f"{c['f1_thesis']:.3f}" for c in cells) + " |")
    lines.append(f"| per-frame macro F1, mean ± 95 % t (n = {cells[0]['frames']}) | " + " | ".join(
        f"{c['frame_macro_f1'][0]:.3f} ± {c['frame_macro_f1'][1]:.3f}" for c in cells) + " |")
    return {"test": "\n".join(lines)}
