"""The shipped classifiers on real labelled KITTI frames: per-class and macro precision, recall, F1 and pixel accuracy.

Each model set's frames are prepared (`prepare_source(..., model_set=SET)`), and two labellings of every frame are
painted back to pixels and scored on its labelled pixels, pooled over the frames: the pLDA argmax (φ) and the
argmax of the fused unary of Eq. 4.1 (ψ: pLDA with the set's FCN votes; the same as φ for a set without an FCN).
The per-frame macro F1 is given as mean ± the 95 % Student-t interval over the frames (n = frames).
Nothing is fitted or chosen here: it reports the shipped models on frames they were not fitted on.

    PYTHONPATH=. python benchmarks/real_classifiers.py --source kitti:../shared/data/kitti_unizg/test \
        --models real simulated --out results/real_classifiers
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from cqp_env.classes import CLASS_NAMES
from cqp_env.metrics import MACRO_CLASSES, frame_confusion, scores, scoring_unit, student_interval
from cqp_env.perception.cache import load_prepared, prepare_source
from cqp_env.perception.pipeline import model_sets
from cqp_env.sources import open_source
from cqp_env.storage import write_text_atomic

LABELLINGS = {"pLDA": lambda problem: problem.plda.argmax(1), "unary": lambda problem: problem.unary.argmax(1)}


def evaluate(source_spec: str, model_set: str, cache: Path, workers: int = 2) -> dict:
    """{labelling: scores of the pooled pixel confusion, plus the per-frame macro F1 and its interval}."""
    source = open_source(source_spec)
    paths = prepare_source(source_spec, cache, model_set=model_set, workers=workers)
    prepared = load_prepared(paths[0].parent)
    result = {"models": prepared.manifest["models"], "frames": len(prepared)}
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


def table(results: dict, source: str) -> str:
    """Markdown: one row per class and the macro row, one column group per model set and labelling."""
    columns = [(model_set, name) for model_set in results for name in LABELLINGS]
    head = " | ".join(f"{model_set} {name} P / R / F1" for model_set, name in columns)
    lines = [f"Pixels of `{source}`, pooled over {next(iter(results.values()))['frames']} frames.", "",
             f"| class | {head} |", "|---" * (len(columns) + 1) + "|"]
    for k in MACRO_CLASSES:
        cells = [results[s][n] for s, n in columns]
        lines.append(f"| {CLASS_NAMES[k]} | " + " | ".join(
            f"{c[f'precision[{CLASS_NAMES[k]}]']:.3f} / {c[f'recall[{CLASS_NAMES[k]}]']:.3f} / {c[f'f1[{CLASS_NAMES[k]}]']:.3f}"
            for c in cells) + " |")
    cells = [results[s][n] for s, n in columns]
    lines.append("| **macro** | " + " | ".join(
        f"{c['macro_precision']:.3f} / {c['macro_recall']:.3f} / {c['macro_f1']:.3f}" for c in cells) + " |")
    lines.append("| pixel accuracy | " + " | ".join(f"{c['accuracy']:.3f}" for c in cells) + " |")
    lines.append("| f1_thesis (2·P̄·R̄/(P̄+R̄)) | " + " | ".join(f"{c['f1_thesis']:.3f}" for c in cells) + " |")
    lines.append(f"| per-frame macro F1, mean ± 95 % t (n = {next(iter(results.values()))['frames']}) | " + " | ".join(
                     f"{c['frame_macro_f1'][0]:.3f} ± {c['frame_macro_f1'][1]:.3f}" for c in cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--source", default="kitti:../shared/data/kitti_unizg/test", help="labelled real frames")
    parser.add_argument("--models", nargs="+", default=["real", "simulated"], choices=tuple(model_sets()))
    parser.add_argument("--out", default="results/real_classifiers", help="folder for the JSON and Markdown tables")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    out = Path(args.out)
    results = {model_set: evaluate(args.source, model_set, out / "cache", args.workers) for model_set in args.models}
    write_text_atomic(out / "real_classifiers.json", json.dumps({"source": args.source, "results": results}, indent=1))
    markdown = table(results, args.source)
    write_text_atomic(out / "real_classifiers.md", markdown)
    print(markdown)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
