"""The dusk ladder's frames reduced to what reference quality needs, under whichever cqp_env is on PYTHONPATH (today's,
or world version 1's from a git worktree): per superpixel the ground truth, its area, the pLDA argmax, S_agree and
S_differ (Eq. 4.6, 4.7), with the code's own classifiers and with other pLDA and FCN files on the same frames.

Run by `cqp-env experiment world-regression` (cqp_env/experiments/world_regression.py), one process per
world, which also names a calibration change to undo (only under today's code):

    PYTHONPATH=WORKTREE python scripts/world_regression_frames.py --out v1.npz --seeds 0 1 2 --frames 10 \
        --severities 0.5 0.75 1.0 --alt-plda PLDA.npz --alt-fcn FCN.npz

Written only from functions both world versions have (SyntheticDrive, overlays.shifted, prepare_frame,
agree_labels, differ_sets, superpixel_vote), so the two worlds are reduced by the same lines.
"""
from __future__ import annotations

import argparse
import contextlib
import os

import numpy as np
from tqdm.auto import tqdm

from cqp_env.perception.fcn import superpixel_vote
from cqp_env.perception.pipeline import PerceptionModels, PerceptionSettings, prepare_frame
from cqp_env.perception.references import agree_labels, differ_sets
from cqp_env.scenarios import range_world_seed
from cqp_env.sources.spec import SYNTHETIC_DEFAULTS
from cqp_env.sources.synthetic import SyntheticDrive, load_profile
from cqp_env.sources.synthetic.overlays import shifted

PROFILE = "drive-0093"      # the ladder's profile (scenarios/dusk_ladder_*.yaml): day world segment 0, dusk segment 1
WORLDS = "calibration"


class Beside:
    """A classifier that answers with `own` and keeps what `other` says of the same input (`.other`)."""

    def __init__(self, own, other):
        self.own, self.other, self.said = own, other, None

    def predict_proba(self, features):
        self.said = self.other.predict_proba(features)
        return self.own.predict_proba(features)

    def predict(self, image):
        self.said = self.other.predict(image)
        return self.own.predict(image)


def segments(severities) -> list:
    """(name, segment index, shift) of the day segment and one dusk segment per severity."""
    return [("day", 0, ())] + [(f"dusk:{s:g}", 1, (("dusk", float(s)),)) for s in severities]


def reduced(problem, other_plda, other_fcn, settings) -> dict:
    """One frame's arrays: gt, size, the pLDA argmax, S_agree and S_differ with the own classifiers, S_agree with
    the other pLDA (own FCN), and S_agree and S_differ with both other classifiers."""
    fcn_other = superpixel_vote(other_fcn, problem.superpixels, problem.m, settings.fcn_min_share)
    hit, ground = problem.laser_hit, problem.on_ground
    return {"gt": problem.gt, "size": problem.size, "plda": problem.plda.argmax(1),
            "plda_other": other_plda.argmax(1), "agree": problem.agree, "differ": problem.differ,
            "agree_plda": agree_labels(other_plda, problem.fcn, hit, ground),
            "agree_both": agree_labels(other_plda, fcn_other, hit, ground),
            "differ_both": differ_sets(fcn_other, hit, ground)}


def collect(seeds, frames, severities, alt_plda, alt_fcn, profile_of=None, patch=contextlib.nullcontext) -> dict:
    """{"SEED/SEGMENT/ARRAY": the frames' arrays concatenated, "SEED/SEGMENT/frames": superpixels per frame}.
    `profile_of(profile)` changes the base profile before the overlay, `patch()` the world's code while rendering."""
    own = PerceptionModels.load(model_set="simulated")
    other = PerceptionModels.load(alt_plda, alt_fcn, model_set="simulated")
    plda, fcn = Beside(own.plda, other.plda), Beside(own.fcn, other.fcn)
    models = PerceptionModels(plda, fcn, own.digest, own.record)
    settings = PerceptionSettings()
    base = load_profile(PROFILE)
    base = profile_of(base) if profile_of else base
    out = {}
    jobs = [(k, name, index, shift) for k in seeds for name, index, shift in segments(severities)]
    with patch(), tqdm(total=len(jobs) * frames, desc="world regression frames", unit="frame") as bar:
        for k, name, index, shift in jobs:
            drive = SyntheticDrive(shifted(base, shift), seed=range_world_seed(WORLDS, k, index),
                                   horizontal_resolution_deg=SYNTHETIC_DEFAULTS["resolution"])
            rows = []
            for i in range(frames):
                problem = prepare_frame(drive.frame(i), settings, models)
                rows.append(reduced(problem, plda.said, fcn.said, settings))
                bar.update()
            for key in rows[0]:
                out[f"{k}/{name}/{key}"] = np.concatenate([row[key] for row in rows])
            out[f"{k}/{name}/frames"] = np.array([len(row["gt"]) for row in rows])
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, help="the .npz file written")
    parser.add_argument("--seeds", type=int, nargs="+", required=True, help="run seeds (calibration worlds)")
    parser.add_argument("--frames", type=int, required=True, help="first frames of every segment")
    parser.add_argument("--severities", type=float, nargs="+", required=True, help="the dusk rungs")
    parser.add_argument("--alt-plda", required=True, help="the other pLDA file, applied beside the own")
    parser.add_argument("--alt-fcn", required=True, help="the other FCN file, applied beside the own")
    parser.add_argument("--undo", default=None, help="a calibration change undone (today's code only; "
                                                     "cqp_env.experiments.world_regression.CHANGES)")
    args = parser.parse_args(argv)
    options = {}
    if args.undo:
        from cqp_env.experiments.world_regression import undone

        options = undone(args.undo)
    arrays = collect(args.seeds, args.frames, args.severities, args.alt_plda, args.alt_fcn, **options)
    partial = f"{args.out}.partial.npz"  # renamed when complete: an interrupted run leaves no file that looks whole
    np.savez_compressed(partial, **arrays)
    os.replace(partial, args.out)


if __name__ == "__main__":
    main()
