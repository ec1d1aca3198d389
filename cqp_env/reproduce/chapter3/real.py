"""Chapter 3 on real labelled KITTI frames: Table 3.2's methods with a pLDA fitted on real training frames, into
DIR/chapter3-real/ (`cqp-env reproduce --chapter 3 --real SOURCE … [--train SOURCE]`).

The image-only methods (unary, ICM, MCMC, LBP, QP) run on every frame; all seven, CQP and HOP included, on the
frames that have a scan. A frame named in two sources is counted once, from the one with a scan. Two protocols as in
the simulated table: `methods` at unit Θ, and `searched`, each image-only method's best common pairwise weight on
the training frames (scored with a pLDA fitted on the other sequences, so their unaries are as good as on unseen
frames); no training frame has a scan, so CQP and HOP take QP's weight. Scores are on pixels (superpixel labels
painted back); intervals are Student-t 95 % over frames. Every frame's results are cached under
DIR/chapter3-real/.frames/ (per frame and weight, atomically), so an interrupted run resumes.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from cqp_env.core.metrics import INTERVAL_NAME, MIN_INTERVAL_VALUES, interval_label, scores
from cqp_env.core.storage import write_text_atomic
from cqp_env.perception.pipeline import model_sets
from cqp_env.reproduce.calibration_frames import (FramePositions, fit_plda, frame_names, prepared_problems,
                                                  sequence_folds)
from cqp_env.reproduce.chapter3 import tables, write_item
from cqp_env.reproduce.chapter3.grid import GRID, best_weight, weight_text
from cqp_env.reproduce.chapter3.inference import PAIRWISE, TABLE_METHODS, WorldResults, frame_record, theta_for
from cqp_env.reproduce.chapter3.summary import macro_row
from cqp_env.reproduce.cells import cell
from cqp_env.reproduce.chapter3.tables import COLUMNS_HEADER, macro_cells, row_agreement
from cqp_env.reproduce.chapter3.thesis import METHOD_NAMES, TABLE_3_2, thesis_entries
from cqp_env.reproduce.chapter3.worlds import plda_problem
from cqp_env.sources import open_source

IMAGE_METHODS = ("unary", "icm", "mcmc", "lbp", "qp")
LASER_METHODS = ("hop", "cqp")
SUBFOLDER = "chapter3-real"


@dataclass
class RealFrame:
    """One real frame: its name, where it comes from, whether it has a scan, its CRF problem and pixel labels."""

    name: str
    spec: str
    position: int
    scanned: bool
    problem: object = None
    pixels: object = None
    key: str = ""


def has_scan(frame) -> bool:
    """Whether a frame carries Velodyne points."""
    return frame.points is not None and len(frame.points) > 0


def collect_frames(specs) -> list:
    """The frames of the real sources, each name once: from a source with a scan when two sources name it."""

    chosen = {}
    for spec in specs:
        source = open_source(spec)
        for position, name in enumerate(frame_names(source)):
            scanned = has_scan(source.frame(position))
            if name not in chosen or (scanned and not chosen[name].scanned):
                chosen[name] = RealFrame(name, str(spec), position, scanned)
    if not chosen:
        raise ValueError(f"reproduce --real: the sources {list(map(str, specs))} hold no frames")
    return sorted(chosen.values(), key=lambda f: f.name)


def prepare(frames, cache_dir, plda_path, progress=True):
    """Give every frame its prepared problem (with the pLDA at `plda_path`) and pixel labels; one prepare per source."""

    by_spec = {}
    for frame in frames:
        by_spec.setdefault(frame.spec, []).append(frame)
    for spec, members in by_spec.items():
        source = open_source(spec)
        subset = FramePositions(source, [f.position for f in members])
        problems = prepared_problems(subset, cache_dir, plda_path, progress=progress)
        for k, (frame, problem) in enumerate(zip(members, problems)):
            labels = source.frame(frame.position).labels
            if labels is None:
                raise ValueError(f"{spec}: frame {frame.name} has no pixel labels to score on")
            frame.problem, frame.pixels = plda_problem(problem), labels
            frame.key = f"{subset.identity}#{k}#models={problem.meta.get('models_digest')}"
    return frames


def frame_results(frame: RealFrame, weight: float, methods, store) -> dict:
    """{method: confusion matrix or None} of `methods` on one frame at `weight`, computing what is not cached."""
    settings = {"frame": frame.key, "weight": float(weight), "pairwise": PAIRWISE}
    digest = hashlib.sha256(frame.key.encode()).hexdigest()[:16]
    results = WorldResults(Path(store) / f"{frame.name}-{digest}" / f"weight_{float(weight):g}.json", settings)
    for method in results.missing(methods):
        results.add(method, [frame_record(frame.problem, frame.pixels, method, weight)], frame.key)
    return {m: results.methods[m]["frames"][0]["confusion"] for m in methods}


def per_frame_scores(frames, weight_of: dict, store, bar=None) -> dict:
    """{method: {("real", k): scores of frame k}} for each method at its weight (laser methods on scanned frames)."""
    result = {m: {} for m in weight_of}
    for k, frame in enumerate(frames):
        for weight in sorted(set(weight_of.values())):
            methods = [m for m, w in weight_of.items() if w == weight and (m in IMAGE_METHODS or frame.scanned)]
            for method, confusion in frame_results(frame, weight, methods, store).items():
                if confusion is not None:
                    result[method][("real", k)] = scores(np.asarray(confusion))
        if bar is not None:
            bar.update()
    return result


def rows_over(frames_scores: dict, methods, indices) -> dict:
    """macro_row over the frames `indices` (each frame one replicate) for each method that scored all of them."""
    rows = {}
    for method in methods:
        per = frames_scores[method]
        present = [k for k in indices if ("real", k) in per]
        if present:
            rows[method] = macro_row(per, present, ["real"])
    return rows


def search_weights(train_frames, store, grid, bar=None) -> tuple[dict, dict]:
    """Each image-only method's best common pairwise weight by mean per-frame macro F1 over the training frames;
    CQP and HOP take QP's. Returns (weight per method, curves {method: {weight: mean F1}})."""
    per_weight = {w: per_frame_scores(train_frames, dict.fromkeys(IMAGE_METHODS, w), store, bar) for w in grid}
    curves = {m: {w: float(np.nanmean([s["macro_f1"] for s in per_weight[w][m].values()])) for w in grid}
              for m in IMAGE_METHODS}
    chosen = {m: best_weight({w: [s["macro_f1"] for s in per_weight[w][m].values()] for w in grid})
              for m in IMAGE_METHODS}
    chosen.update(dict.fromkeys(LASER_METHODS, chosen["qp"]))
    return chosen, curves


def real_plda(train, cache_dir) -> tuple:
    """(model file for the reported frames, {sequence: (model file, positions)} for the opened training source's
    frames: each sequence's with a pLDA fitted on the others)."""
    models = Path(cache_dir) / "models"
    everything = fit_plda([FramePositions(train, range(len(train)))], models)
    try:
        folds = {held: (fit_plda([FramePositions(train, fit)], models), score)
                 for held, (fit, score) in sequence_folds(train).items()}
    except ValueError:  # one sequence, or names without one: the training frames are scored with the full fit
        folds = {"all": (everything, list(range(len(train))))}
    return everything, folds


def reproduce(out, real_specs, train_spec=None, cache_dir=None, grid=GRID, progress: bool = True) -> str:
    """Compute and write Chapter 3 on the real frames under `out`/chapter3-real; return the table as Markdown."""


    out = Path(out)
    folder = out / SUBFOLDER
    folder.mkdir(parents=True, exist_ok=True)
    cache_dir = Path(cache_dir) if cache_dir is not None else out / ".cache"
    store = folder / ".frames"
    frames = collect_frames(real_specs)
    if train_spec is not None:
        train = open_source(train_spec)
        plda_path, folds = real_plda(train, cache_dir)
        provenance, names = f"fitted on every frame of {train_spec}", frame_names(train)
    else:
        plda_path, folds = None, {}  # each source's shipped model set: the real pLDA for real frames
        provenance = ("the shipped model set of each source's provenance (real frames: "
                      f"{model_sets()['real']['pLDA'].relative_to(Path(__file__).parents[2])})")
    prepare(frames, cache_dir, plda_path, progress)
    train_frames = []
    for held, (model, positions) in folds.items():
        members = [RealFrame(names[p], str(train_spec), p, False) for p in positions]
        train_frames += prepare(members, cache_dir, model, progress)
    bar = tqdm(desc="chapter 3 (real)", unit="frame×weight", disable=not progress,
               total=len(frames) * 2 + len(train_frames) * len(grid))
    unit_weights = dict.fromkeys(TABLE_METHODS, 1.0)
    if train_frames:
        chosen, curves = search_weights(train_frames, store, grid, bar)
    else:
        chosen, curves = None, None
    unit = per_frame_scores(frames, unit_weights, store, bar)
    searched = per_frame_scores(frames, chosen, store, bar) if chosen else None
    bar.close()

    every = list(range(len(frames)))
    scanned = [k for k, f in enumerate(frames) if f.scanned]

    def protocol(scores_by_method, weights):
        rows = rows_over(scores_by_method, IMAGE_METHODS, every)
        rows.update(rows_over(scores_by_method, LASER_METHODS, scanned))
        on_scanned = rows_over(scores_by_method, TABLE_METHODS, scanned)
        for method, row in rows.items():
            row["frames"] = len(every if method in IMAGE_METHODS else scanned)
            if weights is not None:
                row.update(pairwise_weight=weights[method], theta=theta_for(weights[method]).tolist())
            row.update(thesis_entries(method))
        return rows, on_scanned

    methods_rows, methods_scanned = protocol(unit, None)
    table = {"methods": methods_rows, "seeds": [], "frame_names": [f.name for f in frames],
             "scanned_frame_names": [frames[k].name for k in scanned], "sources": list(map(str, real_specs)),
             "pLDA": provenance, "unaries": "pLDA posteriors only (FrameProblem.plda)", "pairwise": PAIRWISE,
             "scoring": "pixels: superpixel labels painted back, scored on labelled pixels",
             "interval": "Student-t 95 % over frames (each frame one replicate)",
             "scanned": {"methods": methods_scanned}}
    if searched is not None:
        table["searched"], table["scanned"]["searched"] = protocol(searched, chosen)
        table["searched_on"] = {"source": str(train_spec), "frames": [f.name for f in train_frames],
                                "grid": list(grid), "criterion": "mean per-frame macro F1 over the training frames "
                                "(each scored with a pLDA fitted on the other sequences)",
                                "note": "no training frame has a scan: CQP and HOP take QP's searched weight",
                                "curves": {m: {f"{w:g}": v for w, v in c.items()} for m, c in curves.items()}}
    else:
        table["searched"] = {}
        table["searched_note"] = ("no --train given: the shipped real pLDA runs and only the unit-Θ table is made "
                                  "(the pairwise weight may only be searched on training frames)")
    if len(scanned) >= 2:
        table["comparisons"] = {p: tables.paired_differences(table["scanned"][p]) for p in table["scanned"]}
        table["verdict"] = {p: tables.verdict(c, "frames") for p, c in table["comparisons"].items()}
    table["stand_ins"] = stand_in_rows(out)
    markdown = real_markdown(table)
    write_item(folder, "table_3_2", table, "## Table 3.2 on real KITTI frames\n\n" + markdown)
    write_text_atomic(folder / "README.md", "# Chapter 3 on real KITTI frames\n\n" + markdown + "\n")
    return markdown


def stand_in_rows(out) -> dict | None:
    """The simulated Table 3.2 of the same results folder (OUT/chapter3/table_3_2.json), when one was written."""
    path = Path(out) / "chapter3" / "table_3_2.json"
    if not path.is_file():
        return None
    saved = json.loads(path.read_text())
    return {"file": str(path), "seeds": saved["seeds"], "world_seeds": saved.get("world_seeds"),
            "drives": saved.get("drives"), "frames_per_world": saved.get("frames_per_world"), "methods": saved["methods"]}


def real_markdown(table: dict) -> str:
    """The real table under both protocols, ours ± 95 % over frames, the thesis's in brackets, the stand-ins beside."""

    stand = table.get("stand_ins")
    lines = [f"Real frames: {len(table['frame_names'])} ({', '.join(table['sources'])}); with a scan: "
             f"{len(table['scanned_frame_names'])} ({', '.join(table['scanned_frame_names']) or 'none'}). "
             f"pLDA {table['pLDA']}. Pairwise: contrast-sensitive (Eq. 3.5). Scored on pixels; {INTERVAL_NAME} over "
             f"the row's n frames (the values themselves where n < {MIN_INTERVAL_VALUES}). Thesis (KITTI, Table 3.2) "
             "in brackets — its F1 beside F1 (3.2); "
             "accuracy is per-class binary accuracy (Table 3.2's column), pixel accuracy the overall one.", ""]
    if stand:
        lines += [f"Stand-ins: `{stand['file']}` (evaluation worlds {stand['world_seeds']}, "
                  f"{stand['frames_per_world']} frames per world), unit Θ, {interval_label(len(stand['seeds']))} "
                  "run seeds (each the mean over drives).", ""]
    else:
        lines += ["Stand-ins: none in this results folder (run `cqp-env reproduce --chapter 3` with the same "
                  "`--out` to set them beside).", ""]
    head = f"| method | n | {COLUMNS_HEADER} | stand-ins F1 (macro) | stand-ins F1 (3.2) |"
    for protocol, title in (("methods", "unit Θ for every method (the thesis's protocol)"),
                            ("searched", "each method's best common pairwise weight on the training frames")):
        rows = table.get(protocol) or {}
        if not rows:
            lines += [f"**{protocol}** — {table.get('searched_note', '')}", ""]
            continue
        lines += [f"**{protocol}** — {title}" + (f"; {table['searched_on']['note']}" if protocol == "searched" else ""),
                  "", head + (" weight |" if protocol == "searched" else ""),
                  "|---" * (10 + (protocol == "searched")) + "|"]
        for method in TABLE_METHODS:
            if method not in rows:
                continue
            row = rows[method]
            s = (stand or {}).get("methods", {}).get(method, {})
            extra = f" {weight_text(row['pairwise_weight'])} |" if protocol == "searched" else ""
            lines.append(f"| {METHOD_NAMES[method]} | {row['frames']} | {macro_cells(row, TABLE_3_2[method])} | "
                         f"{cell(s.get('per_seed', {}).get('f1'))} | {cell(s.get('per_seed', {}).get('f1_thesis'))} |"
                         + extra)
        lines += [""] + [f"- {row_agreement(m, rows[m], rows['unary'])}" for m in TABLE_METHODS if m in rows] + [""]
        scanned = table["scanned"].get(protocol, {})
        if scanned:
            lines += [f"On the {len(table['scanned_frame_names'])} frames with a scan, every method: "
                      + "; ".join(f"{METHOD_NAMES[m]} {cell(r['per_seed']['f1'])} macro F1, "
                                  f"{cell(r['per_seed']['f1_thesis'])} F1 (3.2)"
                                  for m, r in scanned.items()) + ".", ""]
        if "verdict" in table and protocol in table["verdict"]:
            lines += [f"Paired over the scanned frames ({protocol}): {table['verdict'][protocol]}", ""]
    return "\n".join(lines)
