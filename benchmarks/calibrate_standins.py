"""Input-side difficulty of the simulated test stand-ins: pLDA macro F1 per stand-in on calibration worlds.

The calibration anchor (docs/design.md "World seeds") is Table 3.2's pLDA F1 of 0.593: on calibration seeds
(2000–2999) the mean over every test stand-in of both chapters should lie near it, each stand-in within ± 0.10.
No CRF and no online learning enter: the score is the pLDA argmax on each superpixel against its majority ground truth, weighted by size
(the env's metric for simulated drives), pooled over the frames of each world; the interval is over worlds.

    .venv/bin/python benchmarks/calibrate_standins.py [--plda FILE] [--seeds 2000 2001] [--frames 4 --every 10]

Each frame's superpixel features, majority labels and sizes are cached in `--cache` by source identity and
frame (as `cqp-env train` caches its samples): use a new folder after changing the simulated world.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from cqp_env.core.classes import N_CLASSES
from cqp_env.core.metrics import confusion_matrix, student_interval, scores

TARGET = 0.593  # Table 3.2, unary (pLDA) F1
STAND_INS = {  # the thesis's test drives and their simulated stand-ins (profile names)
    "0021": "drive-0021", "0038": "drive-0038", "0043": "drive-0043", "0059": "drive-0059",
    "0071": "drive-0071", "0093": "drive-0093", "0095": "drive-0095",
}


def frame_superpixels(frame):
    """Features, majority ground truth (−1 none) and size of every superpixel of a labelled frame."""
    from cqp_env.perception.training import labelled_superpixels

    features, truth, _, size = labelled_superpixels(frame)
    return {"features": features, "gt": truth, "size": size}


def world_f1(model, profile, seed, frames, every, cache, resolution):
    """Pooled pLDA macro F1 over the frames 0, every, 2·every, … of one world."""
    from cqp_env.perception.training import FrameSelection, per_frame_cached
    from cqp_env.sources import open_source

    source = open_source(f"synthetic:{profile}?frames={frames * every}&seed={seed}&resolution={resolution}")
    confusion = np.zeros((N_CLASSES, N_CLASSES))
    for sample in per_frame_cached(FrameSelection([source], every=every), frame_superpixels, "calibration",
                                   {"slic": "default"}, cache, progress=False):
        known = sample["gt"] >= 0
        predicted = model.predict(sample["features"][known])
        confusion += confusion_matrix(sample["gt"][known], predicted, sample["size"][known])
    return scores(confusion)["macro_f1"]


def main():
    from cqp_env.perception.plda import PLDA

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--plda", help="pLDA model file (default: the shipped one)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[2000, 2001, 2002], help="world seeds (calibration range)")
    parser.add_argument("--frames", type=int, default=4, help="frames scored per world")
    parser.add_argument("--every", type=int, default=10, help="spacing of the scored frames")
    parser.add_argument("--resolution", type=float, default=2.0, help="laser resolution (deg): pLDA does not use the scan")
    parser.add_argument("--stand-ins", nargs="+", default=list(STAND_INS), help="drive ids")
    parser.add_argument("--cache", default="out/calibration-cache", help="per-frame feature cache folder")
    parser.add_argument("--json", help="also write the table here")
    args = parser.parse_args()
    if any(not 2000 <= s <= 2999 for s in args.seeds):
        print("note: seeds outside the calibration range 2000–2999")
    model = PLDA.load(args.plda) if args.plda else PLDA.pretrained()
    rows = {}
    print(f"pLDA macro F1 (six classes, superpixels by size) per stand-in, {args.frames} frames every "
          f"{args.every} of worlds {args.seeds}; target {TARGET} ± 0.10 each")
    print(f"{'drive':<6}{'profile':<13}{'pLDA F1':>16}   per world")
    for drive in args.stand_ins:
        profile = STAND_INS[drive]
        per_world = [world_f1(model, profile, seed, args.frames, args.every, args.cache, args.resolution)
                     for seed in args.seeds]
        f1, half = student_interval(per_world)
        rows[drive] = {"profile": profile, "plda_f1": f1, "plda_f1_interval": half, "per_world": per_world}
        flag = "" if abs(f1 - TARGET) <= 0.10 else "  (outside ± 0.10)"
        print(f"{drive:<6}{profile:<13}{f1:>9.3f} ± {half:.3f}   {' '.join(f'{v:.3f}' for v in per_world)}{flag}",
              flush=True)
    mean = float(np.mean([row["plda_f1"] for row in rows.values()]))
    print(f"mean over stand-ins: pLDA F1 {mean:.3f} (target {TARGET})")
    if args.json:
        Path(args.json).write_text(json.dumps({"seeds": args.seeds, "frames": args.frames, "every": args.every,
                                               "plda": args.plda or "shipped", "mean_plda_f1": mean,
                                               "stand_ins": rows}, indent=1))


if __name__ == "__main__":
    main()
