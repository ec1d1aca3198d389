"""The key of a run's result: a digest of everything that changes it, so that a rerun after a change redoes
the run instead of reusing a stale result.

What it covers: the scenario's content (segments, their sources as resolved for this run seed — a KITTI
drive or its stand-in, the simulated profile's knobs or the prepared folder's manifest — world seeds,
blends and knobs, recovery frames, metrics), the env options after overrides with the loss they resolve
to, the perception models and settings (for frame segments), the learner with all its hyperparameters,
and the run seed, the reference rule when it is not the thesis's, and for a user's policy the digest of its source file. The scenario's name, description, learner list and seed list are not in it: they
choose runs, not what a run computes.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import learners
from cqp_env.perception.cache import load_prepared, source_model_set
from cqp_env.perception.pipeline import PIPELINE_VERSION, PerceptionSettings, model_paths, models_digest
from cqp_env.online.scenario_frames import source_keys
from cqp_env.sources.spec import open_source
from cqp_env.scenarios.model import KEY_NEUTRAL_DEFAULTS
# the simulated world's version is imported inside _source_content: its package loads open3d, which a run key of
# KITTI or prepared frames never needs


def run_key(env, learner, seed: int) -> dict:
    """{"digest": 16 hex digits, "fields": what it digests} of one run of `learner` (a Learner) on `env`
    (a SegmentationStream, not yet reset) with run seed `seed`."""
    scenario = env.scenario
    keys = source_keys(scenario, scenario.world_seeds(int(seed)))
    segments = [_segment_fields(segment, key) for segment, key in zip(scenario.segments, keys)]
    fields = {
        "segments": segments,
        "recovery_frames": scenario.recovery_frames,
        "metrics": list(scenario.metrics),
        "env": _plain({k: v for k, v in dataclasses.asdict(env.options).items()
                       if KEY_NEUTRAL_DEFAULTS.get(k, object()) != v}),
        "loss": repr(env.loss_weights),
        "learner": repr(learner),
        "seed": int(seed),
    }
    if env.references != "thesis":  # left out at the default, so keys written before the option existed still hold
        fields["references"] = env.references
    source = None if isinstance(learner, str) else learners.source_digest(learner)  # an oracle names its budget
    if source is not None:  # a user's policy (`--import`): an edited file is a new run
        fields["learner_source"] = source
    if any(segment.kind != "problems" for segment in scenario.segments):
        models = " ".join(models_digest(model_paths(model_set=name)) for name in source_model_sets(keys))
        fields["perception"] = {"models": models, "settings": PerceptionSettings().hash, "pipeline": PIPELINE_VERSION}
    text = json.dumps(fields, sort_keys=True, default=str)
    return {"digest": hashlib.sha256(text.encode()).hexdigest()[:16], "fields": fields}


def _segment_fields(segment, source_key) -> dict:
    """A segment as it runs: its range, join and knobs, and the source it reads with that source's content."""
    fields = {"name": segment.name, "kind": segment.kind, "start": segment.start, "stop": segment.stop,
              "blend": segment.blend, "knobs": _plain(segment.knobs)}
    if source_key is None:  # random problems: the world seed seeds them
        fields["seed"] = segment.seed
        return fields
    spec, world_seed = source_key
    fields.update(source=str(spec), world_seed=int(world_seed), content=_source_content(spec))
    return fields


def source_model_sets(keys) -> list[str]:
    """The shipped model sets that the frame segments' sources are prepared with, by their frames' provenance (a
    prepared folder's models are in its manifest, which its content digests). A simulated world is not opened
    for it: building one takes seconds."""
    return sorted({"simulated" if key[0].kind == "synthetic" else source_model_set(open_source(key[0]))
                   for key in keys if key is not None and key[0].kind != "prepared"})


def _source_content(spec) -> str:
    """What a source's frames depend on beyond its spec: a simulated profile's knobs (it may be a user file
    that was edited) and the world's code version, a prepared folder's manifest; a KITTI folder is its files."""
    if spec.kind == "synthetic":
        from cqp_env.sources.synthetic import WORLD_VERSION

        return f"{spec.profile().digest(16)}#world={WORLD_VERSION}"
    if spec.kind == "prepared":
        manifest = load_prepared(spec.folder()).manifest
        return hashlib.sha256(json.dumps(manifest, sort_keys=True).encode()).hexdigest()[:16]
    return str(Path(spec.folder()).resolve())


def _plain(value):
    """Tuples and nested mappings as JSON-able lists and dicts, with sorted keys."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in sorted(value.items())}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value
