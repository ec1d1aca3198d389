"""Chapter 3 regenerated on held-out drives: Tables 3.2 and 3.3 under two protocols, the energy-domination
measurements, Figures 3.9/3.10 (one frame's CQP iterations) and 3.12 (time against m), into DIR/chapter3/.

Protocols: `methods` gives every method unit Θ (§3.4); `searched` gives each method its best common pairwise
weight (unary weight 1) from a grid scored on training-range worlds of the training drives' stand-ins. Every
world's results are cached under DIR/chapter3/.worlds/ (atomically, per world, weight and method), so an
interrupted run resumes where it stopped.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from cqp_env.crf.compare import CURVE_SIZES, GENERAL_BUDGET
from cqp_env.core.storage import write_text_atomic
from cqp_env.online.scenario_frames import results_cache_dir
from cqp_env.online.source_problems import SourceProblems
from cqp_env.reproduce.chapter3 import figures, tables
from cqp_env.reproduce.chapter3.energy import frame_comparison, tiny_problems, tiny_study
from cqp_env.reproduce.chapter3.grid import GRID, best_weight
from cqp_env.reproduce.chapter3.inference import METHODS, PAIRWISE, TABLE_METHODS, Unit, run_units, theta_for
from cqp_env.reproduce.chapter3.summary import class_rows, macro_row, metric_row, world_scores
from cqp_env.reproduce.chapter3.thesis import thesis_entries
from cqp_env.reproduce.chapter3.worlds import TEST_DRIVES, TRAINING_DRIVES, UNARIES, World, world_frames
from cqp_env.reproduce.files import write_item
from cqp_env.runs.plot_style import curves_label

ALL_METHODS = tuple(METHODS)  # the table's seven and `map`


@dataclass(frozen=True)
class Chapter3Config:
    """What Chapter 3 is computed on: worlds, frames per world, the weight grid and the figures' sizes."""

    run_seeds: tuple = (0, 1, 2, 3, 4)  # evaluation worlds 3000, 3010, …
    training_seeds: tuple = (4, 5)      # training worlds 1040, 1050: not those the classifiers were trained on
    drives: tuple = TEST_DRIVES
    training_drives: tuple = TRAINING_DRIVES
    length: int = 12                    # frames prepared per world
    every: int = 4                      # scored frames of an evaluation world: 0, every, 2·every, …
    training_every: int = 6             # scored frames of a training world
    grid: tuple = GRID
    tiny_problems: int = 30
    tiny_weights: tuple = (1.0, 0.25, 0.0625)
    trace_iterations: int = 25
    figure_sizes: tuple = CURVE_SIZES   # Figure 3.12's problem sizes m
    figure_repeats: int = 3
    general_budget: float = GENERAL_BUDGET  # seconds for the general optimiser per size

    def with_run_seeds(self, seeds) -> "Chapter3Config":
        """The same configuration on other evaluation worlds."""
        return dataclasses.replace(self, run_seeds=tuple(int(s) for s in seeds))


FULL = Chapter3Config()
QUICK = Chapter3Config(run_seeds=(0, 1), training_seeds=(4,), length=1, every=1, training_every=1, grid=(1.0, 0.0625),
                       tiny_problems=6, figure_sizes=(50, 200), figure_repeats=1, general_budget=2.0)


def reproduce(out, config: Chapter3Config = FULL, cache_dir=None, progress: bool = True, workers: int = 2) -> str:
    """Compute and write everything of Chapter 3 under `out` (`workers` processes); return the tables as Markdown."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cache_dir = Path(cache_dir) if cache_dir is not None else results_cache_dir(out)
    store = out / ".worlds"
    training = [World(d, "training", k) for d in config.training_drives for k in config.training_seeds]
    evaluation = [World(d, "evaluation", k) for d in config.drives for k in config.run_seeds]
    for world in training + evaluation:  # prepared here, so that the workers below only read the cache
        SourceProblems(world.spec, config.length, seed=world.seed, cache_dir=cache_dir, progress=progress)
    bar = tqdm(desc="chapter 3", unit="world×weight", disable=not progress)

    def run(units):
        return run_units(units, store, cache_dir, workers=workers, bar=bar)

    # the grid search on training worlds (every method at every weight) and unit Θ on evaluation worlds
    bar.total = len(training) * len(config.grid) + len(evaluation)
    first = run([Unit(world, w, ALL_METHODS, config.length, config.training_every)
                 for world in training for w in config.grid]
                + [Unit(world, 1.0, ALL_METHODS, config.length, config.every) for world in evaluation])
    grid_scores = {(w, world): {m: world_scores(first[(world, w)][m]) for m in ALL_METHODS}
                   for world in training for w in config.grid}
    grid_f1 = {m: {w: [grid_scores[(w, world)][m]["macro_f1"] for world in training] for w in config.grid}
               for m in ALL_METHODS}  # {method: {weight: macro F1 per training world}}
    curves = {m: {w: float(np.mean(values)) for w, values in by_weight.items()} for m, by_weight in grid_f1.items()}
    chosen = {m: best_weight(grid_f1[m]) for m in ALL_METHODS}

    # each method at its chosen weight on the evaluation worlds (the MAP at CQP's)
    weight_of = dict(chosen, map=chosen["cqp"])
    others = sorted(set(weight_of.values()) - {1.0})
    bar.total += len(evaluation) * len(others)
    bar.refresh()
    second = run([Unit(world, w, tuple(m for m in ALL_METHODS if weight_of[m] == w), config.length, config.every)
                  for world in evaluation for w in others])
    bar.close()
    unit = {world: first[(world, 1.0)] for world in evaluation}
    searched = {world: {m: (unit[world] if weight_of[m] == 1.0 else second[(world, weight_of[m])])[m]
                        for m in ALL_METHODS} for world in evaluation}

    def per_world(results, method):
        return {(w.drive, w.run_seed): world_scores(results[w][method]) for w in evaluation}

    seeds, drives = list(config.run_seeds), list(config.drives)
    unit_scores = {m: per_world(unit, m) for m in ALL_METHODS}
    searched_scores = {m: per_world(searched, m) for m in ALL_METHODS}
    methods_rows = {m: macro_row(unit_scores[m], seeds, drives) for m in ALL_METHODS}
    searched_rows = {m: dict(macro_row(searched_scores[m], seeds, drives), pairwise_weight=weight_of[m],
                             theta=theta_for(weight_of[m]).tolist()) for m in ALL_METHODS}
    for m in TABLE_METHODS:
        methods_rows[m].update(thesis_entries(m))
    methods_rows["unary"]["calibration_anchor"] = True
    world_seeds = sorted({w.seed for w in evaluation})
    table = {
        "methods": {m: methods_rows[m] for m in TABLE_METHODS},
        "searched": {m: searched_rows[m] for m in TABLE_METHODS},
        "seeds": seeds, "world_seeds": world_seeds, "drives": [f"synthetic:drive-{d}" for d in drives],
        "frames_per_world": len(range(0, config.length, config.every)), "frames": list(range(0, config.length, config.every)),
        "unaries": UNARIES, "pairwise": PAIRWISE,
        "searched_on": {"world_seeds": sorted({w.seed for w in training}), "seeds": list(config.training_seeds),
                        "frames": list(range(0, config.length, config.training_every)),
                        "drives": [f"synthetic:drive-{d}" for d in config.training_drives],
                        "grid": list(config.grid), "criterion": "mean macro F1 over training worlds"},
        "interval": "Student-t 95 % over run seeds (worlds); each seed's value is the mean over drives",
    }
    table["verdict"] = {"methods": tables.verdict(tables.paired_differences(table["methods"])),
                        "searched": tables.verdict(tables.paired_differences(table["searched"]))}
    table["comparisons"] = {"methods": tables.paired_differences(table["methods"]),
                            "searched": tables.paired_differences(table["searched"])}
    table["agreement"] = tables.agreement(table["methods"])
    write_item(out, "table_3_2", table, "## Table 3.2\n\n" + tables.table_3_2_markdown(table))

    per_class = tables.table_3_3({m: class_rows(unit_scores[m], seeds, drives) for m in ("hop", "cqp")},
                                 {m: class_rows(searched_scores[m], seeds, drives) for m in ("hop", "cqp")})
    per_class.update(seeds=seeds, world_seeds=world_seeds, unaries=UNARIES,
                     searched_weights={m: chosen[m] for m in ("hop", "cqp")})
    write_item(out, "table_3_3", per_class,
           "## Table 3.3 (unit Θ)\n\n" + tables.table_3_3_markdown(per_class) + "\n\n## Table 3.3 (searched weights: "
           f"HOP {chosen['hop']:g}, CQP {chosen['cqp']:g})\n\n" + tables.table_3_3_markdown(per_class, "searched"))

    grid_table = {"curves": {m: {f"{w:g}": v for w, v in c.items()} for m, c in curves.items()},
                  "chosen": chosen, "world_seeds": table["searched_on"]["world_seeds"],
                  "per_world": {m: {f"{w:g}": {world.name: grid_scores[(w, world)][m]["macro_f1"] for world in training}
                                    for w in config.grid} for m in ALL_METHODS}}
    write_item(out, "grid_search", grid_table,
               "## Grid search\n\n" + tables.grid_markdown(grid_f1, chosen, [w.name for w in training]))
    figures.grid_figure(grid_f1, chosen, out / "grid_search.png",
                        f"Macro F1 against the pairwise weight: {curves_label(len(training), 'training worlds')}; "
                        f"{len(config.training_drives)} drives × world seeds {grid_table['world_seeds']}")

    energy = energy_domination(config, unit, searched, chosen["cqp"], unit_scores, searched_scores, seeds, drives, metric_row)
    write_item(out, "energy_domination", energy, "## Energy domination\n\n" + tables.energy_markdown(energy))

    trace_figures(out, evaluation[0], config, cache_dir)
    figures.figure_3_12(out / "figure_3_12", config.figure_sizes, config.figure_repeats, config.general_budget)
    markdown = "\n\n".join((out / f"{name}.md").read_text() for name in
                           ("table_3_2", "table_3_3", "grid_search", "energy_domination"))
    write_text_atomic(out / "README.md", "# Chapter 3 regenerated\n\n" + markdown)
    return markdown


def energy_domination(config, unit, searched, weight, unit_scores, searched_scores, seeds, drives, metric_row) -> dict:
    """Tiny problems (exact MAP) and the evaluation frames (α-expansion MAP at CQP's weight) against CQP's stop."""
    keys = {"f1": "macro_f1", "accuracy": "accuracy"}
    rows = []
    for protocol, results, scores, w in (("methods", unit, unit_scores, 1.0),
                                         ("searched", searched, searched_scores, weight)):
        by_method = {m: metric_row(scores[m], keys, seeds, drives) for m in ("cqp", "map")}
        row = {"protocol": protocol, "weight": w}
        for m, metrics in by_method.items():
            for k in keys:  # (mean, half-width) and the per-seed values the table prints
                row[f"{m}_{k}"] = (metrics[k], metrics[f"{k}_interval"])
                row[f"{m}_{k}_per_seed"] = metrics["per_seed"][k]
        row["objective"] = frame_comparison({world: {m: r[m] for m in ("cqp", "map")} for world, r in results.items()})
        rows.append(row)
    return {"tiny": tiny_study(tiny_problems(config.tiny_problems), config.tiny_weights), "frames": rows,
            "seeds": seeds, "map": "α-expansion with the laser segments as hard constraints (HOP, γ = 10⁶·|c|)"}


def trace_figures(out: Path, world: World, config: Chapter3Config, cache_dir):
    """Figures 3.9 and 3.10 for the first scored frame of the first evaluation world, at unit Θ."""
    position, problem, _ = world_frames(world, config.length, config.every, cache_dir).frames[0]
    trace = figures.cqp_trace(problem, theta_for(1.0), PAIRWISE, config.trace_iterations)
    frame = SourceProblems(world.spec, config.length, seed=world.seed, cache_dir=cache_dir, progress=False).frame(position)
    about = f"synthetic:drive-{world.drive}, world {world.seed}, frame {position}, unit Θ, pLDA unaries"
    figures.figure_3_9(problem, trace, None if frame is None else frame.image, out / "figure_3_9.png",
                       f"CQP's labelling over iterations ({about})")
    figures.figure_3_10(trace, out / "figure_3_10.png", f"CQP's objective over iterations ({about})")
    figures.write_trace_data(trace, problem, out / "figure_3_9_3_10.json",
                             {"drive": world.spec, "world_seed": world.seed, "frame": position, "theta": "unit"})
