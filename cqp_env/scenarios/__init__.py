"""Scenario files: an ordered list of segments (stretches of a stream drawn from one source) joined by
abrupt or gradual switches, plus env options, the learners to compare, seeds and metrics to report.

`load_scenario(path_or_mapping)` validates everything up front; every problem is a `ScenarioError`
naming the file, the line (from YAML node marks), the key path and the bad value. Unknown keys are
errors, relative paths (folders, profile files) resolve against the scenario file's folder, and YAML is
read with SafeLoader only. Sources are `cqp_env.sources.spec.SourceSpec`s, parsed once here.

    segments:
      - name: urban                       # segment names must be unique
        problems: {m: 400}                # random_problem knobs (problem-level drift), or
        # source: kitti:2011_09_26_drive_0093  # kitti:<date>_drive_<id> (under the KITTI root) | kitti:<dir>
        #   | prepared:<dir> | synthetic:<profile name or profile.yaml>[?resolution=D&shift=dusk:0.5,fog:0.2]
        # stand_in: synthetic:urban-traffic  # required for kitti:, used when the drive is absent
        frames: 40                        # a count, or [start, stop) into the source
        seed: 1                           # simulated drive / random problem seed
      - name: drift
        problems: {m: 400, bias: [0, 0, 0, 1.5, 0, 0, 0]}
        frames: 40
        seed: 2
        join: {gradual: 10}               # or `abrupt` (default)
    env: {B: 5, gradient: autodiff, loss: thesis}  # loss: thesis | thesis-per-step | tuned | loss.yaml
    learners: [frozen, adagrad, "adagrad-reset:delta=0.01"]
    seeds: [0, 1]
    metrics: [accuracy, macro_f1, recovery]
    recovery_frames: 50                 # frames after a switch the recovery metric averages
    worlds: fixed                       # fixed (each segment's own seed) | training | calibration | evaluation

Under a range of worlds, run seed k gives segment i the world seed base + 10·k + i (base 1000, 2000, 3000;
`Scenario.world_seeds`), for frame and problem segments alike, so that run seeds are different worlds.

This module reads and validates files; what a scenario is (the dataclasses, and the env options' checks)
lives in `scenarios.model`, reading YAML with its lines in `scenarios.reader`.
"""
from __future__ import annotations

import copy
import inspect
import re
from dataclasses import replace
from pathlib import Path


import learners
from cqp_env.crf import LossWeights, random_problem
from cqp_env.crf.loss_file import NAMES, is_named, named_loss
from cqp_env.core.metrics import SUMMARY_METRICS
from cqp_env.scenarios.model import (ENV_CHOICES, RANGE_RUN_SEEDS, RANGE_SEGMENTS, WORLD_RANGES, WORLDS, EnvOptionError,
                                     EnvOptions, Scenario, ScenarioError, Segment, range_world_seed)
from cqp_env.scenarios.reader import Reader, read_marked
from cqp_env.sources.spec import KINDS, SourceSpec, SourceSpecError

__all__ = ["DEFAULT_LEARNERS", "ENV_CHOICES", "RANGE_RUN_SEEDS", "RANGE_SEGMENTS", "SHIPPED_DIR", "WORLDS",
           "WORLD_RANGES", "EnvOptionError", "EnvOptions", "Scenario", "ScenarioError", "Segment", "cut_mapping", "derived_mapping",
           "fixed_worlds", "knob_defaults", "load_scenario", "range_world_seed", "scenario_path"]

SEGMENT_KEYS = {"name", "source", "stand_in", "problems", "frames", "seed", "join"}
TOP_KEYS = {"name", "description", "segments", "env", "learners", "seeds", "metrics", "recovery_frames", "worlds"}
DEFAULT_LEARNERS = ("frozen", "adagrad", "adagrad-reset")
# The scenarios a name alone finds, inside the package: in the repository `shipped` is a link to the top-level
# scenarios/ (the one copy), and the wheel's build copies that folder in as package data (pyproject.toml).
SHIPPED_DIR = Path(__file__).resolve().parent / "shipped"


def load_scenario(source) -> Scenario:
    """Read and validate a scenario from a YAML file path, the name of a shipped scenario
    (``problems_switch_small``: ``scenarios/problems_switch_small.yaml``, from any folder) or a parsed mapping."""
    if isinstance(source, Scenario):
        return source
    if isinstance(source, dict):
        return _build(copy.deepcopy(source), Reader("<scenario mapping>", {}), base=Path.cwd(), path=None)
    path = scenario_path(source)
    data, reader = read_marked(path)
    return _build(data, reader, base=path.parent, path=path)


def scenario_path(source) -> Path:
    """The file a scenario argument names: the path itself when it is a file, else the shipped scenario of that
    name (also when a folder of that name is here, e.g. a contest's --out); neither is a ScenarioError with the
    closest file or shipped name (a mistyped name or suffix)."""
    path = Path(source).expanduser()
    shipped = SHIPPED_DIR / f"{path.name.removesuffix('.yaml')}.yaml"
    if path.exists() and not path.is_dir():
        return path
    if path.parent == Path(".") and shipped.is_file():
        return shipped
    names = shipped_names()
    if path.is_dir():
        raise ScenarioError(f"{source}: a folder, not a scenario file; shipped scenarios (by name, from any folder): "
                            f"{', '.join(names)}")
    nearby = sorted(p.name for p in path.parent.glob("*.y*ml")) if path.parent.is_dir() else []
    guess = learners.did_you_mean(path.name, nearby) or learners.did_you_mean(path.stem, names)
    raise ScenarioError(f"{source}: no such scenario file{guess}; shipped scenarios (by name, from any folder): "
                        f"{', '.join(names)}")


def shipped_names() -> list:
    """Names of the shipped scenarios, the ones a name alone finds."""
    return sorted(p.stem for p in SHIPPED_DIR.glob("*.yaml"))


def derived_mapping(scenario, **changes) -> dict:
    """A validated scenario (a Scenario, or a file read now) as a plain mapping — its document as written, with
    its paths made absolute and top-level keys replaced by `changes` — to write a variant of a scenario
    elsewhere (e.g. a shorter one for a demo, or the record of a run's worlds)."""
    scenario = load_scenario(scenario)
    data = copy.deepcopy(scenario.document)
    for raw, segment in zip(data["segments"], scenario.segments):
        if "source" in raw:
            raw["source"] = str(segment.spec)
        if segment.stand_in:
            raw["stand_in"] = str(segment.stand_in)
    if "loss" in data.get("env", {}):
        data["env"]["loss"] = scenario.env.loss  # a loss file's path made absolute, like the sources'
    data.update(changes)
    return data


def cut_mapping(scenario, frames=None, recovery_frames=None, **changes) -> dict:
    """`derived_mapping` with every segment cut to its first `frames` frames (None: its own), a gradual join to at
    most half of its segment and recovery over at most `recovery_frames` and the shortest segment — a shorter
    variant of a scenario (Chapter 4's configurations, `cqp-env contest --frames`)."""
    mapping = derived_mapping(scenario, **changes)
    for raw in mapping["segments"]:
        if frames is not None:
            span = raw["frames"]
            raw["frames"] = [span[0], min(span[1], span[0] + int(frames))] if isinstance(span, list) \
                else min(int(span), int(frames))
        length = raw["frames"][1] - raw["frames"][0] if isinstance(raw["frames"], list) else int(raw["frames"])
        join = raw.get("join")
        if isinstance(join, dict) and "gradual" in join:
            join["gradual"] = max(1, min(int(join["gradual"]), length // 2))
    shortest = min(s["frames"][1] - s["frames"][0] if isinstance(s["frames"], list) else int(s["frames"])
                   for s in mapping["segments"])
    recovery = int(mapping.get("recovery_frames", 50)) if recovery_frames is None else int(recovery_frames)
    mapping["recovery_frames"] = max(1, min(recovery, shortest))
    return mapping


def fixed_worlds(scenario, run_seed: int, worlds: str | None = None, path=None) -> Scenario:
    """A scenario whose worlds are those run seed k gets under `worlds` (default: the scenario's own), set as
    each segment's `seed` with `worlds: fixed`, so that running it needs no run seed to find them; `path` is
    where its record is (`fixed_worlds_mapping`), if written. Choosing other worlds than the file's appends
    `.<worlds>` to the scenario's name, so that results on different worlds never share a folder."""
    scenario = load_scenario(scenario)
    chosen = worlds or scenario.worlds
    if chosen not in WORLDS:
        raise ScenarioError(f"{scenario.path or scenario.name}: worlds: must be one of {', '.join(WORLDS)} "
                            f"(got {chosen!r})")
    seeds = replace(scenario, worlds=chosen).world_seeds(run_seed)
    name = scenario.name if chosen == scenario.worlds else f"{scenario.name}.{chosen}"
    segments = tuple(replace(segment, seed=seed) for segment, seed in zip(scenario.segments, seeds))
    document = derived_mapping(scenario, name=name, worlds="fixed")
    for raw, seed in zip(document["segments"], seeds):
        raw["seed"] = seed
    return replace(scenario, name=name, segments=segments, worlds="fixed", document=document,
                   path=Path(path) if path is not None else scenario.path)


def _build(data, reader: Reader, base: Path, path) -> Scenario:
    reader.mapping(data, (), TOP_KEYS, required={"segments"})
    name = reader.string(data["name"], ("name",)) if "name" in data else (path.stem if path else "scenario")
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", name):
        reader.fail(("name",), "must be letters, digits, '_', '.' or '-' (it names the results folder)", name)
    raw_segments = data["segments"]
    if not isinstance(raw_segments, list) or not raw_segments:
        reader.fail(("segments",), "must be a non-empty list of segments", raw_segments)
    segments = []
    for i, raw in enumerate(raw_segments):
        segments.append(_segment(raw, ("segments", i), reader, base, previous=segments[-1] if segments else None))
    names = [s.name for s in segments]
    for i, n in enumerate(names):
        if n in names[:i]:
            reader.fail(("segments", i, "name"), "segment names must be unique", n)
    env, loss = _env_options(data.get("env", {}), ("env",), reader, base)
    learners = tuple(reader.string_list(data["learners"], ("learners",))) if "learners" in data else DEFAULT_LEARNERS
    for i, spec in enumerate(learners):
        _check_learner(spec, ("learners", i), reader)
    seeds = (0,)
    if "seeds" in data:
        if not isinstance(data["seeds"], list) or not data["seeds"]:
            reader.fail(("seeds",), "must be a non-empty list of integers", data["seeds"])
        seeds = tuple(reader.integer(s, ("seeds", i), minimum=0) for i, s in enumerate(data["seeds"]))
        if len(set(seeds)) != len(seeds):
            reader.fail(("seeds",), "seeds must be distinct", list(seeds))
    metrics = ("accuracy", "macro_f1", "recovery")
    if "metrics" in data:
        metrics = tuple(reader.string_list(data["metrics"], ("metrics",)))
        for i, metric in enumerate(metrics):
            if metric not in SUMMARY_METRICS:
                reader.fail(("metrics", i), f"unknown metric; choose from {', '.join(SUMMARY_METRICS)}", metric)
    recovery = reader.integer(data["recovery_frames"], ("recovery_frames",), minimum=1) if "recovery_frames" in data else 50
    description = reader.string(data["description"], ("description",)) if "description" in data else ""
    worlds = _worlds(data.get("worlds", "fixed"), reader, len(segments), seeds)
    return Scenario(name=name, segments=tuple(segments), env=env, learners=learners, seeds=seeds,
                    metrics=metrics, recovery_frames=recovery, description=description, path=path, worlds=worlds,
                    document=data, loss=loss)


def _worlds(value, reader: Reader, n_segments: int, seeds) -> str:
    """`worlds:` fixed or a range; a range gives each run seed 10 consecutive world seeds, one per segment."""
    if value not in WORLDS:
        reader.fail(("worlds",), f"must be one of {', '.join(WORLDS)}", value)
    if value != "fixed" and n_segments > RANGE_SEGMENTS:
        reader.fail(("worlds",), f"worlds from a range take at most {RANGE_SEGMENTS} segments (base + 10·k + i), "
                    f"this scenario has {n_segments}", value)
    for i, seed in enumerate(seeds if value != "fixed" else ()):
        if seed >= RANGE_RUN_SEEDS:
            reader.fail(("seeds", i), f"run seeds under worlds: {value} must be < {RANGE_RUN_SEEDS}", seed)
    return value


def _segment(raw, path, reader: Reader, base: Path, previous) -> Segment:
    reader.mapping(raw, path, SEGMENT_KEYS, required={"name", "frames"})
    name = reader.string(raw["name"], path + ("name",))
    if ("source" in raw) == ("problems" in raw):
        reader.fail(path, "give exactly one of 'source' (a frame source) or 'problems' (random_problem knobs)")
    frames = raw["frames"]
    if isinstance(frames, list):
        if len(frames) != 2:
            reader.fail(path + ("frames",), "a range must be [start, stop]", frames)
        start = reader.integer(frames[0], path + ("frames", 0), minimum=0)
        stop = reader.integer(frames[1], path + ("frames", 1), minimum=0)
        if stop <= start:
            reader.fail(path + ("frames",), "range stop must be greater than start", frames)
    else:
        start, stop = 0, reader.integer(frames, path + ("frames",), minimum=1)
    seed = reader.integer(raw["seed"], path + ("seed",), minimum=0) if "seed" in raw else 0
    blend = _join(raw.get("join", "abrupt"), path + ("join",), reader)
    if blend and previous is None:
        reader.fail(path + ("join",), "the first segment cannot join a previous one gradually", raw["join"])
    if blend > stop - start:
        reader.fail(path + ("join", "gradual"), f"blend longer than the segment's {stop - start} frames", blend)
    if "problems" in raw:
        if "stand_in" in raw:
            reader.fail(path + ("stand_in",), "only kitti: sources take a stand-in", raw["stand_in"])
        knobs = _knobs(raw["problems"], path + ("problems",), reader)
        if blend and previous.kind != "problems":
            reader.fail(path + ("join",), "a problems segment can blend only from another problems segment", raw["join"])
        if blend:
            _check_blendable(previous, knobs, path, reader)
        return Segment(name, "problems", "", start, stop, seed, blend, knobs)
    spec = _source_spec(raw["source"], path + ("source",), reader, base)
    stand_in = None
    if spec.kind == "kitti":
        if "stand_in" not in raw:
            reader.fail(path, "a kitti: source needs a 'stand_in' (synthetic: or prepared:) used when the drive is absent")
        stand_in = _source_spec(raw["stand_in"], path + ("stand_in",), reader, base)
        if stand_in.kind == "kitti":
            reader.fail(path + ("stand_in",), "a stand-in must be synthetic: or prepared:", raw["stand_in"])
    elif "stand_in" in raw:
        reader.fail(path + ("stand_in",), "only kitti: sources take a stand-in", raw["stand_in"])
    if blend and previous.kind == "problems":
        reader.fail(path + ("join",), "a frame segment cannot blend from a problems segment", raw["join"])
    return Segment(name, spec.kind, spec, start, stop, seed, blend, {}, stand_in)


def _join(value, path, reader: Reader) -> int:
    if value == "abrupt":
        return 0
    if isinstance(value, dict):
        reader.mapping(value, path, {"gradual"}, required={"gradual"})
        return reader.integer(value["gradual"], path + ("gradual",), minimum=1)
    reader.fail(path, "must be 'abrupt' or {gradual: k}", value)


def _source_spec(value, path, reader: Reader, base: Path) -> SourceSpec:
    """A segment's source: parsed, relative paths resolved against `base`, a synthetic profile loaded (with its
    overlays) so that a bad profile file fails now, naming its key."""
    text = reader.string(value, path)
    try:
        spec = SourceSpec.parse(text)
    except SourceSpecError as error:
        reader.fail(path, str(error))
    if not text.startswith(f"{spec.kind}:"):
        reader.fail(path, f"must be <kind>:<argument> with kind one of {', '.join(KINDS)}", text)
    if {"frames", "seed"} & set(dict(spec.options)):
        reader.fail(path, "give frames and seed as the segment's 'frames' and 'seed' keys, not in the spec", text)
    spec = spec.resolved(base)
    if spec.kind == "synthetic":
        try:
            spec.profile()
        except SourceSpecError as error:
            reader.fail(path, str(error))
    return spec


def knob_defaults() -> dict:
    """random_problem's keyword defaults (None where the default is a computed vector)."""
    return {name: p.default for name, p in inspect.signature(random_problem).parameters.items()
            if p.default is not inspect.Parameter.empty}


def _check_blendable(previous: Segment, knobs: dict, path, reader: Reader):
    """A gradual join interpolates knobs; one given on one side only needs a numeric default to start from."""
    defaults = knob_defaults()
    for key in sorted(set(previous.knobs) ^ set(knobs)):
        default = defaults.get(key)
        if isinstance(default, bool) or not isinstance(default, (int, float)):
            reader.fail(path + ("problems",), f"knob '{key}' has no numeric default to blend from: give it in both "
                        f"'{previous.name}' and this segment", key)


def _knobs(value, path, reader: Reader) -> dict:
    """random_problem knobs: names must be parameters of cqp_env.crf.random_problem."""
    if not isinstance(value, dict):
        reader.fail(path, "must be a mapping of random_problem knobs", value)

    parameters = inspect.signature(random_problem).parameters
    takes_any = any(p.kind == p.VAR_KEYWORD for p in parameters.values())
    allowed = {n for n, p in parameters.items() if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)}
    for key, knob in value.items():
        if key == "seed":
            reader.fail(path + (key,), "set the segment's own 'seed' key instead (the run seed is mixed in)", knob)
        if key not in allowed and not takes_any:
            reader.fail(path + (key,), f"unknown random_problem knob; allowed: {', '.join(sorted(allowed))}", key)
        _check_knob_value(knob, path + (key,), reader)
    if "m" not in value:
        reader.fail(path, "missing required knob 'm' (number of superpixels)")
    reader.integer(value["m"], path + ("m",), minimum=2)
    return dict(value)


def _check_knob_value(knob, path, reader: Reader):
    if isinstance(knob, list):
        for i, item in enumerate(knob):
            _check_knob_value(item, path + (i,), reader)
    elif isinstance(knob, (int, float)) and not isinstance(knob, bool):
        reader.number(knob, path)
    elif not isinstance(knob, (str, bool)):
        reader.fail(path, "knob values must be numbers, strings, booleans or lists of them", knob)


def _env_options(value, path, reader: Reader, base: Path) -> tuple:
    """(EnvOptions, the LossChoice they name with their loss_weights on top): the loss file is read here, once."""
    allowed = set(EnvOptions.__dataclass_fields__)
    reader.mapping(value, path, allowed)
    options = dict(value)
    named = None
    if "loss" in options:  # a loss file is named relative to the scenario file
        options["loss"], named = _loss(options["loss"], path + ("loss",), reader, base)
    if "loss_weights" in options:
        options["loss_weights"] = _loss_weights(options["loss_weights"], path + ("loss_weights",), reader)
    try:
        env = EnvOptions(**options)
    except EnvOptionError as error:
        reader.fail(path + (error.field,), error.reason, error.value)
    try:
        loss = (named or named_loss(env.loss)).with_overrides(env.loss_weights)
    except ValueError as error:
        reader.fail(path + ("loss_weights",), f"invalid loss ({error})", env.loss_weights)
    return env, loss


def _loss(value, path, reader: Reader, base: Path) -> tuple:
    """`loss:` a built-in name, or a loss file (relative to the scenario file) read and validated now:
    (the name or the file's absolute path, its LossChoice)."""
    if not isinstance(value, str) or not value:
        reader.fail(path, f"must be one of {', '.join(NAMES)} or the path of a loss file", value)
    resolved = value if is_named(value) else str((base / value).expanduser().resolve())
    try:
        return resolved, named_loss(resolved)
    except ValueError as error:
        reader.fail(path, f"invalid loss ({error})", value)


def _loss_weights(value, path, reader: Reader) -> dict:
    """Loss weights (Table 4.1): keys must be fields of cqp_env.crf.LossWeights; values numbers or lists."""
    if not isinstance(value, dict):
        reader.fail(path, "must be a mapping of LossWeights fields", value)

    allowed = set(LossWeights.__dataclass_fields__)
    for key, weight in value.items():
        if key not in allowed:
            reader.fail(path + (key,), f"unknown loss weight; allowed: {', '.join(sorted(allowed))}", key)
        _check_knob_value(weight, path + (key,), reader)
    return dict(value)


def _check_learner(spec, path, reader: Reader):
    """A learner spec is NAME or NAME:k=v,...; NAME must be one of learners.available()."""
    name = spec.split(":", 1)[0]
    if name not in learners.available():
        hint = learners.did_you_mean(name, learners.available())
        reader.fail(path, f"unknown learner{hint}; available: {', '.join(sorted(learners.available()))}", spec)
    try:
        learners.make_from_spec(spec)
    except (TypeError, ValueError) as error:
        reader.fail(path, f"invalid learner spec ({error})", spec)
