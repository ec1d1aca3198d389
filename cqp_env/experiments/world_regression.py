"""Why the references went wrong at dusk on the calibrated world (issue 33, item 2): reference quality (S_agree per
class, S_differ; `cqp_env.signal_quality.reference_quality`) on the dusk ladder's worlds, world version 1 (its own
code, from a git worktree of V1_COMMIT) against the calibrated world with one calibration change undone at a time,
and each world with the other world's classifiers on the same frames (a classifier's effect apart from the world's).

Frames come from scripts/world_regression_frames.py, one process per world (a change is undone in that process
only); the day segment and one dusk segment per rung, calibration worlds (seeds 2000 + 10·k, + 1 at dusk).
"""
from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import tempfile
from dataclasses import fields, replace
from functools import lru_cache
from pathlib import Path
from types import SimpleNamespace
from unittest import mock

import numpy as np
import yaml

from cqp_env.core.classes import CLASS_NAMES, N_CLASSES, VEGETATION
from cqp_env.core.metrics import format_interval, interval_label
from cqp_env.experiments.study import REPO
from cqp_env.oracle import class_weights
from cqp_env.signal_quality import reference_quality
# cqp_env.sources.synthetic is imported inside the functions that read profiles or patch the world: it loads open3d

SUMMARY = ("the dusk regression of the references: world version 1 against the calibrated world, one change undone "
           "at a time")
PAGE = "docs/results/2026-12-25-world-regression.md"
V1_COMMIT = "e3d3aae"  # main before the calibration was merged (2006860's first parent): world version 1
SCRIPT = REPO / "scripts" / "world_regression_frames.py"
MODELS = Path("cqp_env") / "perception" / "models"
PROFILES = Path("cqp_env") / "sources" / "synthetic" / "profiles"
PROFILE = "drive-0093"  # the ladder's profile (scenarios/dusk_ladder_*.yaml)
V1_PROFILE = ("urban-traffic", "drive-0093")  # the ladder's profile and the one it extends, as world version 1 had them

# The calibration's changes of the ladder's world, each as the profile knobs it set and the code it changed
# (docs/results/2026-12-18-world-calibration.md K1–K3, 2026-12-24-world-calibration.md K4–K5); "undo" puts the
# knobs back to world version 1's values and the code back to what V1_COMMIT ran.
CHANGES = {
    "sun-sky": {"what": "direct sun ×2.5 against sky light ×0.3 under a clear sky: near-black shadows (K4)",
                "commit": "bede122", "knobs": ()},
    "tone": {"what": "tone curve linear to a hard clip, exposure scale 0.72, sky 2.7, exposure 1.0–1.5 (K4)",
             "commit": "bede122", "knobs": (("lighting", "exposure"),)},
    "camera": {"what": "camera noise 0.002–0.006 and blur 0.5–0.75 px instead of 0.03–0.045 and 0.8–1.2 (K1)",
               "commit": "a8357fe", "knobs": (("camera", "noise"), ("camera", "blur_sigma"))},
    "vegetation": {"what": "street trees 10–16 per 100 m (9–15 m), hedges, verges and lawns instead of 0.5–2 "
                           "trees (K2)",
                   "commit": "a8357fe, bede122",
                   "knobs": (("vegetation", "trees_per_100m"), ("vegetation", "tree_height"),
                             ("vegetation", "hedges_per_100m"), ("street", "verge_width"),
                             ("street", "paved_frontage"))},
    "textures": {"what": "leaf clusters, facade weathering, street repairs, four more facade tints (K3)",
                 "commit": "a8357fe", "knobs": ()},
    "people": {"what": "pedestrians 0.5–1.5 and cyclists 0.2 per 100 m instead of 3–6 and 0.5 (K5)",
               "commit": "bede122", "knobs": (("people", "pedestrians_per_100m"), ("people", "cyclists_per_100m"))},
}
# undone together; the last one is world version 1 with the calibrated sun and sky light alone
BUNDLES = {"light": ("sun-sky", "tone"), "all": tuple(CHANGES),
           "all-but-sun-sky": tuple(name for name in CHANGES if name != "sun-sky")}
PARAMETERS = {
    "full": {"seeds": [0, 1, 2], "frames": 6, "severities": [0.5, 0.75, 1.0], "world_v1": True,
             "undo": ["sun-sky", "tone", "light", "camera", "vegetation", "textures", "people", "all",
                      "all-but-sun-sky"]},
    "quick": {"seeds": [0], "frames": 1, "severities": [1.0], "world_v1": False, "undo": ["sun-sky"]},
}
MODEL_SETS = {"own": ("agree", "differ"), "other pLDA": ("agree_plda", "differ"),
              "other pLDA and FCN": ("agree_both", "differ_both")}


def _git(*args, **options):
    return subprocess.run(["git", "-C", str(REPO), *args], check=True, capture_output=True, **options).stdout


@lru_cache(maxsize=1)
def v1_profile():
    """The ladder's profile as world version 1 read it: its files at V1_COMMIT through today's profile reader."""
    from cqp_env.sources.synthetic import load_profile

    with tempfile.TemporaryDirectory(prefix="cqp-env-v1-profile-") as folder:
        for name in V1_PROFILE:
            data = yaml.safe_load(_git("show", f"{V1_COMMIT}:{PROFILES / name}.yaml"))
            if "extends" in data:  # the v1 parent beside it, not today's shipped one
                data["extends"] = str(Path(folder) / f"{data['extends']}.yaml")
            (Path(folder) / f"{name}.yaml").write_text(yaml.safe_dump(data))
        return load_profile(Path(folder) / f"{V1_PROFILE[-1]}.yaml")


def knobs_undone(profile, names):
    """`profile` with the knobs of the changes `names` at world version 1's values."""
    old = v1_profile()
    sections = {}
    for name in names:
        for section, knob in CHANGES[name]["knobs"]:
            sections.setdefault(section, {})[knob] = getattr(getattr(old, section), knob)
    return replace(profile, **{s: replace(getattr(profile, s), **k) for s, k in sections.items()})


def profile_differences(profile) -> list:
    """The knobs ("section.knob") where `profile` differs from world version 1's ladder profile."""
    old = v1_profile()
    return [f"{section.name}.{knob.name}" for section in fields(old) if section.name not in ("name", "description")
            for knob in fields(getattr(old, section.name))
            if getattr(getattr(profile, section.name), knob.name) != getattr(getattr(old, section.name), knob.name)]


def _v1_tone_table():
    """World version 1's tone curve: a soft shoulder, then display gamma 1.5."""
    from cqp_env.sources import synthetic

    steps, top = synthetic.shading.TONE_STEPS, synthetic.shading.TONE_MAX
    x = (np.arange(steps, dtype=np.float64) + 0.5) * top / steps
    return ((1 - np.exp(-1.6 * x)) ** (1 / 1.5)).astype(np.float32)


def _code_undone(name):
    """The mock patches that put the world's code of change `name` back to V1_COMMIT's."""
    from cqp_env.sources import synthetic

    scenery, shading, textures = synthetic.scenery, synthetic.shading, synthetic.textures
    return {"sun-sky": [mock.patch.multiple(shading, SUN_GAIN=1.0, CLEAR_SKY_LIGHT=1.0, OVERCAST_SKY_LIGHT=1.5)],
            "tone": [mock.patch.multiple(shading, SKY_BRIGHTNESS=1.8, EXPOSURE_SCALE=0.6, _tone_table=_v1_tone_table)],
            "textures": [mock.patch.object(textures, "DETAIL", False),
                         mock.patch.object(scenery, "FACADE_TINTS", scenery.FACADE_TINTS[:8])],
            }.get(name, [])


def undone(name: str) -> dict:
    """The frames script's options for a change (or bundle) undone: {"profile_of", "patch"}."""
    names = BUNDLES.get(name, (name,))
    if any(n not in CHANGES for n in names):
        raise ValueError(f"unknown calibration change {name!r} (known: {', '.join([*CHANGES, *BUNDLES])})")

    @contextlib.contextmanager
    def patch():
        with contextlib.ExitStack() as stack:
            for n in names:
                for patcher in _code_undone(n):
                    stack.enter_context(patcher)
            yield

    return {"profile_of": lambda profile: knobs_undone(profile, names), "patch": patch}


def frames_file(out: Path, p: dict, pythonpath: Path, alt_models: Path, undo: str | None = None) -> Path:
    """Run the frames script in its own process under the cqp_env at `pythonpath` (kept when it exists)."""
    if out.is_file():
        return out
    command = [sys.executable, str(SCRIPT), "--out", str(out), "--seeds", *map(str, p["seeds"]),
               "--frames", str(p["frames"]), "--severities", *map(str, p["severities"]),
               "--alt-plda", str(alt_models / "plda.npz"), "--alt-fcn", str(alt_models / "fcn.npz")]
    command += ["--undo", undo] if undo else []
    subprocess.run(command, check=True, env={**os.environ, "PYTHONPATH": str(pythonpath)})
    return out


def v1_models(workdir: Path) -> Path:
    """World version 1's shipped simulator pLDA and FCN, from V1_COMMIT into workdir/v1-models."""
    folder = workdir / "v1-models"
    folder.mkdir(parents=True, exist_ok=True)
    for name in ("plda.npz", "fcn.npz"):
        if not (folder / name).is_file():
            (folder / name).write_bytes(_git("show", f"{V1_COMMIT}:{MODELS / name}"))
    return folder


@contextlib.contextmanager
def v1_worktree(workdir: Path):
    """A detached git worktree of V1_COMMIT under workdir, removed afterwards."""
    tree = workdir / "world-v1"
    if not tree.is_dir():
        _git("worktree", "add", "--detach", str(tree), V1_COMMIT)
    try:
        yield tree
    finally:
        _git("worktree", "remove", "--force", str(tree))


def run(parameters: dict, workdir: Path) -> dict:
    """{"parameters", "v1_commit", "changes", "worlds": {world: {segment: {models: {"seeds": [quality per seed],
    "pooled": quality}}}}, "reconstruction"}."""
    from cqp_env.sources.synthetic import load_profile

    p, workdir = parameters, Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    old_models, today_models = v1_models(workdir), REPO / MODELS
    files = {"calibrated": frames_file(workdir / "calibrated.npz", p, REPO, old_models)}
    for name in p["undo"]:
        files[f"undo {name}"] = frames_file(workdir / f"undo-{name}.npz", p, REPO, old_models, undo=name)
    if p["world_v1"]:
        if not (workdir / "v1.npz").is_file():
            with v1_worktree(workdir) as tree:
                frames_file(workdir / "v1.npz", p, tree, today_models)
        files["version 1"] = workdir / "v1.npz"
    arrays = {world: dict(np.load(path)) for world, path in files.items()}
    data = {"parameters": p, "v1_commit": V1_COMMIT,
            "changes": {name: {"what": c["what"], "commit": c["commit"]} for name, c in CHANGES.items()},
            "worlds": {world: world_quality(a, p) for world, a in arrays.items()}}
    if "version 1" in arrays and "undo all" in arrays:
        data["reconstruction"] = reconstruction(arrays["version 1"], arrays["undo all"],
                                                profile_differences(knobs_undone(load_profile(PROFILE), CHANGES)))
    return data


def segment_names(p: dict) -> list:
    return ["day"] + [f"dusk:{s:g}" for s in p["severities"]]


def frame_problems(a: dict, prefix: str, agree: str, differ: str) -> list:
    """Per frame, the namespace `reference_quality` and `class_weights` read (agree, differ, gt, size, m)."""
    bounds = np.cumsum([0, *a[f"{prefix}/frames"]])
    return [SimpleNamespace(agree=a[f"{prefix}/{agree}"][lo:hi], differ=a[f"{prefix}/{differ}"][lo:hi],
                            gt=a[f"{prefix}/gt"][lo:hi], size=a[f"{prefix}/size"][lo:hi], m=hi - lo)
            for lo, hi in zip(bounds[:-1], bounds[1:])]


def plda_quality(a: dict, prefixes: list, key: str) -> dict:
    """The pLDA argmax's accuracy over the labelled area and, per ground-truth class, the share of its area that
    pLDA calls vegetation (the one reference set with no laser or FCN condition)."""
    confusion = np.zeros((N_CLASSES, N_CLASSES))  # truth × pLDA argmax, area
    for prefix in prefixes:
        gt, known = a[f"{prefix}/gt"], a[f"{prefix}/gt"] >= 0
        np.add.at(confusion, (gt[known], a[f"{prefix}/{key}"][known]), a[f"{prefix}/size"][known])
    area = confusion.sum(1)
    return {"accuracy": float(np.trace(confusion) / area.sum()),
            "called_vegetation": {name: float(confusion[c, VEGETATION] / area[c]) if area[c] else float("nan")
                                  for c, name in enumerate(CLASS_NAMES)}}


def world_quality(a: dict, p: dict) -> dict:
    """Per segment and classifier set: reference quality per seed and pooled over the seeds' frames, and pLDA's."""
    out = {}
    for segment in segment_names(p):
        prefixes = [f"{k}/{segment}" for k in p["seeds"]]
        out[segment] = {}
        for models, (agree, differ) in MODEL_SETS.items():
            per_seed = [frame_problems(a, prefix, agree, differ) for prefix in prefixes]
            quality = [reference_quality(problems, [class_weights(q) for q in problems]) for problems in per_seed]
            pooled = [q for problems in per_seed for q in problems]
            out[segment][models] = {
                "seeds": quality, "pooled": reference_quality(pooled, [class_weights(q) for q in pooled]),
                "plda": plda_quality(a, prefixes, "plda_other" if "pLDA" in models else "plda")}
    return out


def reconstruction(v1: dict, undone_all: dict, knobs_left: list) -> dict:
    """How exactly today's code with every change undone renders world version 1: frames whose ground truth and
    superpixels agree, and whose references with world version 1's classifiers equal world version 1's own."""
    frames = [k.rsplit("/", 1)[0] for k in v1 if k.endswith("/frames")]
    same_truth = same_references = total = 0
    for prefix in frames:
        for lo, hi, lo2, hi2 in zip(*_bounds(v1, prefix), *_bounds(undone_all, prefix)):
            total += 1
            if hi - lo == hi2 - lo2 and np.array_equal(v1[f"{prefix}/gt"][lo:hi], undone_all[f"{prefix}/gt"][lo2:hi2]):
                same_truth += 1
                same_references += all(np.array_equal(v1[f"{prefix}/{own}"][lo:hi],
                                                      undone_all[f"{prefix}/{old}"][lo2:hi2])
                                       for own, old in (("agree", "agree_both"), ("differ", "differ_both")))
    return {"frames": total, "same_ground_truth": same_truth, "same_references": same_references,
            "profile_knobs_left": knobs_left}


def _bounds(a, prefix):
    bounds = np.cumsum([0, *a[f"{prefix}/frames"]])
    return bounds[:-1], bounds[1:]


def _rows(data: dict) -> list:
    """(label, world, classifier set) of every table row: each world with its own classifiers and the other
    world's, then every change undone (today's classifiers)."""
    other = {"version 1": "calibrated", "calibrated": "version 1"}
    rows = [(f"{world} · {'own classifiers' if models == 'own' else models.replace('other', other[world])}",
             world, models)
            for world in ("version 1", "calibrated") if world in data["worlds"] for models in MODEL_SETS]
    undone_worlds = [world for world in data["worlds"] if world.startswith("undo")]
    return rows + [(f"calibrated, {world} · {'own' if models == 'own' else 'version 1 pLDA and FCN'}", world, models)
                   for world in undone_worlds for models in ("own", "other pLDA and FCN")
                   if models == "own" or world == "undo all-but-sun-sky"]


def _cell(*values) -> str:
    return " / ".join("—" if not np.isfinite(v) else f"{v:.2f}" for v in values)


def segment_table(data: dict, segment: str) -> str:
    """Every row's references pooled over the seeds' frames: area and accuracy, per class share of the reference
    area / accuracy, S_differ's error (all sets, S_vehicle), pLDA's accuracy and its vegetation calls."""
    classes = [c for c in CLASS_NAMES if c != "unknown"]
    lines = ["| world · classifiers | reference area / accuracy | " + " | ".join(classes) +
             " | S_differ error (all / S_vehicle) | pLDA accuracy | pLDA says vegetation on ground / building |",
             "|---|---|" + "---|" * len(classes) + "---|---|---|"]
    for label, world, models in _rows(data):
        entry = data["worlds"][world][segment][models]
        q, plda = entry["pooled"], entry["plda"]
        cells = [_cell(q["area_share"], q["accuracy"])]
        cells += [_cell(q["classes"][c]["share"], q["classes"][c]["accuracy"]) for c in classes]
        cells += [_cell(q["differ"]["error"], q["differ"]["classes"]["vehicle"]["error"]), _cell(plda["accuracy"]),
                  _cell(plda["called_vegetation"]["ground"], plda["called_vegetation"]["building"])]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def spread_table(data: dict) -> str:
    """Reference accuracy and vegetation references' share / accuracy per world (own classifiers), per segment,
    over the seeds (`format_interval`)."""
    p = data["parameters"]
    segments = segment_names(p)
    lines = [f"Per world and segment, {interval_label(len(p['seeds']))} seeds: reference accuracy; vegetation "
             "references' share of the reference area; their accuracy.", "",
             "| world · own classifiers | " + " | ".join(segments) + " |", "|---|" + "---|" * len(segments)]
    for label, world, models in _rows(data):
        if models != "own":
            continue
        cells = []
        for segment in segments:
            seeds = data["worlds"][world][segment][models]["seeds"]
            figures = ([q["accuracy"] for q in seeds], [q["classes"]["vegetation"]["share"] for q in seeds],
                       [q["classes"]["vegetation"]["accuracy"] for q in seeds])
            cells.append("; ".join(format_interval(values, digits=2) for values in figures))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def paired_table(data: dict) -> str:
    """Per world (own classifiers) and segment, the change against the calibrated world on the same seeds: of the
    references' accuracy, and of the labelled area carrying a wrong reference (area share × (1 − accuracy))."""
    p = data["parameters"]
    segments = segment_names(p)

    def figures(world, segment):
        seeds = data["worlds"][world][segment]["own"]["seeds"]
        return np.array([[q["accuracy"], q["area_share"] * (1 - q["accuracy"])] for q in seeds])

    lines = [f"Paired by seed against the calibrated world ({interval_label(len(p['seeds']))} seeds): change of the "
             "reference accuracy; change of the share of the labelled area with a wrong reference.", "",
             "| world · own classifiers | " + " | ".join(segments) + " |", "|---|" + "---|" * len(segments)]
    for label, world, models in _rows(data):
        if models != "own" or world == "calibrated":
            continue
        cells = []
        for segment in segments:
            change = figures(world, segment) - figures("calibrated", segment)
            cells.append("; ".join(format_interval(change[:, i], digits=2, signed=True) for i in range(2)))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def blocks(data: dict) -> dict:
    """The changes, one table per segment (pooled over seeds), the spread over seeds, the reconstruction check."""
    p = data["parameters"]
    out = {"changes": "\n".join(["| change | commit | what the calibration did |", "|---|---|---|"] +
                                [f"| {name} | {c['commit']} | {c['what']} |" for name, c in data["changes"].items()] +
                                [f"| {name} (bundle) | | {' + '.join(names)} |" for name, names in BUNDLES.items()])}
    for segment in segment_names(p):
        out[segment] = (f"Segment {segment}, calibration worlds of run seeds {', '.join(map(str, p['seeds']))}, first "
                        f"{p['frames']} frames each, pooled (cells: share of the reference area / accuracy).\n\n"
                        + segment_table(data, segment))
    out["spread"] = spread_table(data)
    out["paired"] = paired_table(data)
    if "reconstruction" in data:
        r = data["reconstruction"]
        left = ", ".join(r["profile_knobs_left"]) or "none"
        out["reconstruction"] = (f"Today's code with every change undone against world version 1's own code, on the "
                                 f"same {r['frames']} frames: the same superpixels and ground truth on "
                                 f"{r['same_ground_truth']}, the same S_agree and S_differ (world version 1's "
                                 f"classifiers on both) on {r['same_references']}; profile knobs still different: "
                                 f"{left}.")
    return out
