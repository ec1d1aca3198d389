"""The simulated world measured against real KITTI (docs/world_vs_kitti.md): the test stand-ins on calibration
worlds beside real frames, by one scoring unit (superpixels weighted by size against their majority ground truth)
and the same code (cqp_env.reproduce.world_statistics): class shares; pLDA macro F1, f1_thesis and accuracy; error
locality; the CRF's effect (QP − unary) at unit Θ and at the best common pairwise weight; the laser's coverage and
group purity. Simulated side: every stand-in with the shipped simulator pLDA and with one fitted on as many
training-world frames as a real fold has. Real side: the training frames, each sequence scored with a pLDA fitted
on the others (leave one sequence out); laser figures from real scans; the test frames printed beside as a check,
with the pLDA of every training frame and the training frames' best weight: nothing is chosen on them."""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

from cqp_env.core.storage import write_text_atomic
from cqp_env.experiments.study import REPO
from cqp_env.perception.pipeline import model_paths, models_digest
from cqp_env.reproduce.calibration_frames import FramePositions, fit_plda, prepared_problems, sequence_folds
from cqp_env.reproduce.chapter3.grid import GRID, weight_text
from cqp_env.reproduce.files import json_safe
from cqp_env.reproduce.world_statistics import LASER_KEYS, Population, frame_statistics, population_row
from cqp_env.scenarios import WORLD_RANGES
from cqp_env.sources import open_source

SUMMARY = "the test stand-ins on calibration worlds beside real KITTI frames: class shares, pLDA, CRF effect, laser"
PAGE = "docs/results/world_vs_kitti.md"
DATA = REPO.parent / "shared" / "data"
STAND_INS = {  # the thesis's test drives and their simulated stand-ins (profile names)
    "0021": "drive-0021", "0038": "drive-0038", "0043": "drive-0043", "0059": "drive-0059",
    "0071": "drive-0071", "0093": "drive-0093", "0095": "drive-0095",
}
# training-world frames for the simulator pLDA of a real fold's size: the training drives' stand-ins (§3.4)
SIM_TRAINING = (("drive-0048", 1000), ("drive-0091", 1001), ("drive-0106", 1002), ("drive-0048", 1003))
SHOWN_CLASSES = ("ground", "vegetation", "building", "sky", "vehicle", "pedestrian_cyclist")
REAL = {"train": f"kitti:{DATA / 'kitti_unizg' / 'train'}", "test": [f"kitti:{DATA / 'kitti_unizg' / 'test'}"],
        "laser": [f"kitti:{DATA / 'kitti_object'}"],
        "purity": [f"kitti:{DATA / 'semantickitti' / 'sequences' / s}" for s in ("00", "08")]}
# the confirming block of calibration worlds (2100, 2110, 2120), frames 0 and 10 of each; the quick variant one
# stand-in's first frame of one world, no real frames
PARAMETERS = {
    "full": {"stand_ins": list(STAND_INS), "worlds": "calibration", "world_offsets": [100, 110, 120], "frames": 2,
             "every": 10, "sim_train_frames": 16, "real": True},
    "quick": {"stand_ins": ["0093"], "worlds": "calibration", "world_offsets": [100], "frames": 1, "every": 10,
              "sim_train_frames": 4, "real": False},
}


def run(parameters: dict, workdir: Path) -> dict:
    """{"parameters", "seeds", "grid", "interval", "rows": one population_row per population} with prepared
    frames, fitted models and per-frame figures cached under workdir (a rerun reads them)."""
    p, cache = parameters, Path(workdir)
    seeds = [WORLD_RANGES[p["worlds"]] + offset for offset in p["world_offsets"]]
    rows = (real_rows(cache) if p["real"] else []) + simulated_rows(p, seeds, cache)
    return json_safe({"parameters": parameters, "seeds": seeds, "grid": list(GRID),
                      "interval": "Student-t 95 % over frames", "rows": rows})


def records_of(source, cache: Path, plda_path=None, laser: bool = True) -> list:
    """frame_statistics of every frame of an opened source, prepared with `plda_path` (default: the shipped pLDA of
    the source's provenance), cached per source and the models' bytes (a retrained shipped model is not the same)."""
    models = models_digest(model_paths(plda_path, model_set=getattr(source, "provenance", "simulated")))
    key = hashlib.sha256(json.dumps([source.identity, models, laser, list(GRID)]).encode()).hexdigest()[:20]
    path = cache / "statistics" / f"{key}.json"
    if path.is_file():
        return json.loads(path.read_text())
    records = [frame_statistics(problem, GRID, laser=laser)
               for problem in prepared_problems(source, cache, plda_path=plda_path, progress=False)]
    write_text_atomic(path, json.dumps(records))
    return records


def simulated_source(profile: str, seed: int, frames: int, every: int, resolution=None):
    """Frames 0, every, … (`frames` of them) of a stand-in's world at full scan resolution unless `resolution`."""
    options = f"frames={(frames - 1) * every + 1}&seed={seed}" + (f"&resolution={resolution}" if resolution else "")
    return FramePositions(open_source(f"synthetic:{profile}?{options}"), range(0, (frames - 1) * every + 1, every))


def simulated_rows(p: dict, seeds: list, cache: Path) -> list:
    """Per stand-in and together, with the shipped simulator pLDA and with the one fitted on `sim_train_frames`."""
    per_source = -(-p["sim_train_frames"] // len(SIM_TRAINING))
    training = [simulated_source(profile, seed, per_source, 10, resolution=2.0) for profile, seed in SIM_TRAINING]
    small = fit_plda(training, cache / "models", progress=False)
    rows = []
    for label, plda in (("sim pLDA", None), (f"sim pLDA, {p['sim_train_frames']} frames", small)):
        first, together = len(rows), []
        for drive in p["stand_ins"]:
            records = [r for seed in seeds for r in
                       records_of(simulated_source(STAND_INS[drive], seed, p["frames"], p["every"]), cache, plda)]
            together += records
            rows.append(population_row(Population(
                f"{drive} ({label})", f"synthetic:{STAND_INS[drive]}, worlds {seeds}, frames "
                f"0..{(p['frames'] - 1) * p['every']} every {p['every']}", records)))
        rows.append(population_row(Population(f"stand-ins together ({label})",
                                              f"drives {', '.join(p['stand_ins'])}, worlds {seeds}", together)))
        for row in rows[first:]:
            row["shares_repeated"] = plda is small  # the same frames: their class shares and laser already shown
    return rows


def real_rows(cache: Path) -> list:
    """The real training frames (leave one sequence out), the laser scans, and the test frames' check row."""
    models = cache / "models"
    train = open_source(REAL["train"])
    records = []
    for fit, score in sequence_folds(train).values():
        model = fit_plda([FramePositions(train, fit)], models, progress=False)
        records += records_of(FramePositions(train, score), cache, model, laser=False)
    training = population_row(Population("real training frames (leave one sequence out)",
                                         "kitti_unizg/train, pLDA fitted on the other sequences", records))
    rows = [training]
    everything = fit_plda([FramePositions(train, range(len(train)))], models, progress=False)
    for name, specs, keys in (("real scans (laser hits, area in groups)", REAL["laser"], ("laser_hits", "group_area")),
                              ("real scans with point labels (group purity)", REAL["purity"], LASER_KEYS)):
        scans = [r for spec in specs for r in records_of(open_source(spec), cache, everything)]
        row = population_row(Population(name, ", ".join(Path(s).name for s in specs), scans))
        rows.append({k: v for k, v in row.items() if k in ("name", "about", "frames", *keys)})
    test = [r for spec in REAL["test"] for r in records_of(open_source(spec), cache, everything, laser=False)]
    rows.append(population_row(Population("real test frames (check, not a target)",
                                          "kitti_unizg/test, pLDA fitted on all of kitti_unizg/train; best weight "
                                          "from the training frames", test), weight=training["best_weight"]))
    return rows


def cell(entry) -> str:
    if entry is None or entry.get("mean") is None:
        return "—"
    return f"{entry['mean']:.3f} ± {entry['interval']:.3f}"


def blocks(data: dict) -> dict:
    """The world-versus-KITTI tables (class shares; pLDA and the CRF; the laser): one row per population, mean ±
    Student-t 95 % over its frames (n frames)."""
    rows = data["rows"]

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
    scanned = [row for row in rows if not row.get("shares_repeated")
               and any((row.get(k) or {}).get("n") for k in LASER_KEYS)]
    return {
        "shares": table([f"share {c}" for c in SHOWN_CLASSES],
                        lambda row: [cell(row["class_shares"][c]) for c in SHOWN_CLASSES],
                        [row for row in imaged if not row.get("shares_repeated")]),
        "classifier-and-crf": table(["pLDA F1 (macro)", "pLDA F1 (3.2)", "pLDA accuracy", "error locality",
                                     "QP − unary F1, unit Θ", "QP − unary accuracy, unit Θ", "best weight",
                                     "QP − unary F1, best", "QP − unary accuracy, best"], crf_cells, imaged),
        "laser": table(["superpixels with hits", "area in laser groups", "group purity"],
                       lambda row: [cell(row.get(k)) for k in LASER_KEYS], scanned),
    }
