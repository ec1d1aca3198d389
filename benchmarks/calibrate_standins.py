"""The simulated world measured against real KITTI: the test stand-ins on calibration worlds beside real frames.

One scoring unit for both sides (superpixels weighted by size against their majority ground truth) and the same
code (cqp_env.reproduce.world_statistics): class shares of labelled pixels; pLDA macro F1, f1_thesis (Table 3.2's
F1) and accuracy; error locality (the share of pLDA's error area a size-weighted neighbour vote of the unary labels
fixes); the CRF's effect (QP − unary, macro F1 and accuracy) at unit Θ and at the best common pairwise weight; and
the laser's coverage (superpixels with hits, area in laser groups, group purity), at full scan resolution.
Every figure is a mean ± Student-t 95 % interval over frames (n given).

Simulated side: every test stand-in on calibration worlds (2000–2999), with the shipped simulator pLDA and with a
simulator pLDA fitted on as many training-world frames as each real fold has (`--sim-train-frames`, 16).
Real side (`--real-train`, a labelled folder of several KITTI sequences): each sequence scored with a pLDA fitted
on the others (leave one sequence out); laser hits and area in groups from the scans of `--real-laser` (no labels
needed); group purity from `--real-purity` (scans with point labels: superpixel truth from their labelled points).
`--real-test` frames are scored with a pLDA fitted on all of `--real-train` and the training frames' best weight,
printed beside as a check: nothing is fitted, searched or chosen on them.

    .venv/bin/python benchmarks/calibrate_standins.py --seeds 2000 2010 2020 --frames 2 --every 10 \\
        --real-train kitti:../shared/data/kitti_unizg/train --real-test kitti:../shared/data/kitti_unizg/test \\
        --real-laser kitti:../shared/data/kitti_object \\
        --real-purity kitti:../shared/data/semantickitti/sequences/00 kitti:../shared/data/semantickitti/sequences/08

Prepared frames, fitted models and per-frame figures are cached under `--cache` (keyed by source identity, settings
and model): a re-run reads them; use a new folder after changing the simulated world.
"""
from __future__ import annotations

import argparse
import hashlib
import json
from pathlib import Path


from cqp_env.reproduce.calibration_frames import FramePositions, fit_plda, prepared_problems, sequence_folds
from cqp_env.reproduce.files import json_safe
from cqp_env.reproduce.chapter3.grid import GRID, weight_text
from cqp_env.reproduce.world_statistics import LASER_KEYS, Population, frame_statistics, population_row
from cqp_env.core.storage import write_text_atomic
from cqp_env.sources import open_source

STAND_INS = {  # the thesis's test drives and their simulated stand-ins (profile names)
    "0021": "drive-0021", "0038": "drive-0038", "0043": "drive-0043", "0059": "drive-0059",
    "0071": "drive-0071", "0093": "drive-0093", "0095": "drive-0095",
}
# training-world frames for the simulator pLDA of a real fold's size: the training drives' stand-ins (§3.4)
SIM_TRAINING = (("drive-0048", 1000), ("drive-0091", 1001), ("drive-0106", 1002), ("drive-0048", 1003))
SHOWN_CLASSES = ("ground", "vegetation", "building", "sky", "vehicle", "pedestrian_cyclist")


def records_of(source, cache, plda_path=None, laser=True, progress=True) -> list:
    """frame_statistics of every frame of an opened source, prepared with `plda_path`, cached per source and model."""

    key = hashlib.sha256(json.dumps([source.identity, str(plda_path and Path(plda_path).name), laser,
                                     list(GRID)]).encode()).hexdigest()[:20]
    path = Path(cache) / "statistics" / f"{key}.json"
    if path.is_file():
        return json.loads(path.read_text())
    problems = prepared_problems(source, cache, plda_path=plda_path, progress=progress)
    records = [frame_statistics(problem, GRID, laser=laser) for problem in problems]
    write_text_atomic(path, json.dumps(records))
    return records


def simulated_source(profile, seed, frames, every, resolution=None):
    """Frames 0, every, … (`frames` of them) of a stand-in's world at full scan resolution unless `resolution`."""

    options = f"frames={(frames - 1) * every + 1}&seed={seed}" + (f"&resolution={resolution}" if resolution else "")
    return FramePositions(open_source(f"synthetic:{profile}?{options}"), range(0, (frames - 1) * every + 1, every))


def simulated_rows(args) -> list:
    """Per stand-in and together, with the shipped simulator pLDA and with the one fitted on `--sim-train-frames`."""
    per_source = -(-args.sim_train_frames // len(SIM_TRAINING))
    training = [simulated_source(profile, seed, per_source, 10, resolution=2.0) for profile, seed in SIM_TRAINING]
    small = fit_plda(training, Path(args.cache) / "models")
    rows = []
    for label, plda in (("sim pLDA", args.plda), (f"sim pLDA, {args.sim_train_frames} frames", small)):
        first = len(rows)
        together = []
        for drive in args.stand_ins:
            records = [r for seed in args.seeds for r in
                       records_of(simulated_source(STAND_INS[drive], seed, args.frames, args.every), args.cache, plda)]
            together += records
            rows.append(population_row(Population(f"{drive} ({label})", f"synthetic:{STAND_INS[drive]}, worlds "
                                                  f"{args.seeds}, frames 0..{(args.frames - 1) * args.every} every {args.every}",
                                                  records)))
        rows.append(population_row(Population(f"stand-ins together ({label})",
                                              f"drives {', '.join(args.stand_ins)}, worlds {args.seeds}", together)))
        for row in rows[first:]:
            row["shares_repeated"] = plda is small  # the same frames: their class shares and laser already shown
    return rows


def real_rows(args) -> list:
    """The real training frames (leave one sequence out), the laser scans, and the test frames' check row."""

    models = Path(args.cache) / "models"
    train = open_source(args.real_train)
    records = []
    for held, (fit, score) in sequence_folds(train).items():
        model = fit_plda([FramePositions(train, fit)], models)
        records += records_of(FramePositions(train, score), args.cache, model, laser=False)
    training = population_row(Population("real training frames (leave one sequence out)",
                                         f"{args.real_train}, pLDA fitted on the other sequences", records))
    rows = [training]
    everything = fit_plda([FramePositions(train, range(len(train)))], models)
    for name, specs, keys in (("real scans (laser hits, area in groups)", args.real_laser, ("laser_hits", "group_area")),
                              ("real scans with point labels (group purity)", args.real_purity, LASER_KEYS)):
        if specs:
            scans = [r for spec in specs for r in records_of(open_source(spec), args.cache, everything)]
            row = population_row(Population(name, ", ".join(specs), scans))
            rows.append({k: v for k, v in row.items()
                         if k in ("name", "about", "frames", *keys)})
    if args.real_test:
        test = [r for spec in args.real_test for r in records_of(open_source(spec), args.cache, everything, laser=False)]
        row = population_row(Population("real test frames (check, not a target)",
                                        f"{', '.join(args.real_test)}, pLDA fitted on all of {args.real_train}; "
                                        "best weight from the training frames", test), weight=training["best_weight"])
        rows.append(row)
    return rows


def cell(entry) -> str:
    if entry is None or entry.get("mean") is None:
        return "—"
    return f"{entry['mean']:.3f} ± {entry['interval']:.3f}"


def markdown(rows) -> str:
    """The world-versus-KITTI tables (class shares; pLDA and the CRF; the laser): one row per population, mean ±
    Student-t 95 % over its frames (n frames)."""
    def table(head, cells_of, chosen):
        lines = ["| population | n | " + " | ".join(head) + " |", "|---" * (len(head) + 2) + "|"]
        lines += [f"| {row['name']} | {row['frames']} | " + " | ".join(cells_of(row)) + " |" for row in chosen]
        return "\n".join(lines)

    def crf_cells(row):
        unit, best = row["crf_unit"], row["crf_best"]
        return ([cell(row[k]) for k in ("plda_f1", "plda_f1_thesis", "plda_accuracy", "error_locality")]
                + [cell(unit["f1"]), cell(unit["accuracy"]), weight_text(row["best_weight"]), cell(best["f1"]),
                   cell(best["accuracy"])])

    imaged = [row for row in rows if "class_shares" in row and row["plda_f1"]["n"]]
    scanned = [row for row in rows if not row.get("shares_repeated") and any((row.get(k) or {}).get("n") for k in LASER_KEYS)]
    return "\n\n".join((
        table([f"share {c}" for c in SHOWN_CLASSES], lambda row: [cell(row["class_shares"][c]) for c in SHOWN_CLASSES],
              [row for row in imaged if not row.get("shares_repeated")]),
        table(["pLDA F1 (macro)", "pLDA F1 (3.2)", "pLDA accuracy", "error locality", "QP − unary F1, unit Θ",
               "QP − unary accuracy, unit Θ", "best weight", "QP − unary F1, best", "QP − unary accuracy, best"],
              crf_cells, imaged),
        table(["superpixels with hits", "area in laser groups", "group purity"],
              lambda row: [cell(row.get(k)) for k in LASER_KEYS], scanned)))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--plda", help="simulator pLDA model file (default: the shipped one)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[2000, 2010, 2020], help="world seeds (calibration range)")
    parser.add_argument("--frames", type=int, default=2, help="frames scored per world")
    parser.add_argument("--every", type=int, default=10, help="spacing of the scored frames")
    parser.add_argument("--stand-ins", nargs="+", default=list(STAND_INS), choices=list(STAND_INS), help="drive ids")
    parser.add_argument("--sim-train-frames", type=int, default=16,
                        help="training-world frames of the small simulator pLDA (a real fold's 16)")
    parser.add_argument("--real-train", help="real labelled frames of several sequences (leave one sequence out)")
    parser.add_argument("--real-test", nargs="+", default=[], help="real frames printed beside as a check")
    parser.add_argument("--real-laser", nargs="+", default=[], help="real scans for laser hits and area in groups")
    parser.add_argument("--real-purity", nargs="+", default=[], help="real scans with point labels for group purity")
    parser.add_argument("--cache", default="out/calibration-cache", help="cache folder")
    parser.add_argument("--json", help="also write the rows here")
    parser.add_argument("--markdown", help="also write the table here")
    args = parser.parse_args()
    if any(not 2000 <= s <= 2999 for s in args.seeds):
        parser.error(f"--seeds must lie in the calibration range 2000–2999, got {args.seeds}")
    if args.real_test and not args.real_train:
        parser.error("--real-test needs --real-train (its pLDA and pairwise weight come from the training frames)")
    rows = (real_rows(args) if args.real_train else []) + simulated_rows(args)
    table = markdown(rows)
    print(table)
    about = {"seeds": args.seeds, "frames": args.frames, "every": args.every, "plda": args.plda or "shipped",
             "grid": list(GRID), "interval": "Student-t 95 % over frames", "rows": rows}
    if args.json:
        write_text_atomic(Path(args.json), json.dumps(json_safe(about), indent=1, allow_nan=False))
    if args.markdown:
        write_text_atomic(Path(args.markdown), table + "\n")


if __name__ == "__main__":
    main()
