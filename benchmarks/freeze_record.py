"""The freeze of docs/design.md "Freezing", written down: what the evaluation runs will run — the code version, the
simulated world (its code version and every shipped profile's knob fingerprint), the shipped classifiers, the
losses and the learners' tuned specs — so that a later result can be checked against it.

    .venv/bin/python benchmarks/freeze_record.py --out docs/results/2026-12-24-freeze.json
"""
from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
from pathlib import Path

from cqp_env.core.storage import write_text_atomic
from cqp_env.crf.loss_file import resolve_loss
from cqp_env.perception.pipeline import PIPELINE_VERSION, model_paths, model_sets, models_digest
from cqp_env.runs.learner_specs import LEARNERS_PATH, read_learner_specs
from cqp_env.sources.synthetic import WORLD_VERSION, available_profiles, load_profile

REPO = Path(__file__).resolve().parents[1]


def file_digest(path) -> str:
    """16 hex digits of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def git(*args) -> str:
    return subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True, check=True).stdout.strip()


def freeze_record() -> dict:
    """Everything the evaluation depends on, by digest (profiles as `synthetic:` identities fingerprint them)."""
    profiles = {name: load_profile(name).digest() for name in available_profiles()}
    models = {}
    for name in model_sets():
        paths = model_paths(model_set=name)
        models[name] = {"digest": models_digest(paths),
                        "files": {role: {"path": str(Path(p).relative_to(REPO)), "sha256": file_digest(p)}
                                  for role, p in paths.items() if p is not None}}
    return {
        "commit": git("rev-parse", "HEAD"),
        "uncommitted_changes": bool(git("status", "--porcelain", "--untracked-files=no")),
        "world_version": WORLD_VERSION,
        "pipeline_version": PIPELINE_VERSION,
        "profiles": profiles,
        "models": models,
        "losses": {name: resolve_loss(name).digest for name in ("thesis", "tuned")},
        "learner_specs": {"path": str(LEARNERS_PATH.relative_to(REPO)), "sha256": file_digest(LEARNERS_PATH),
                          "specs": read_learner_specs()},
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, help="also write the record here (JSON)")
    args = parser.parse_args()
    text = json.dumps(freeze_record(), indent=1, default=str)
    print(text)
    if args.out:
        write_text_atomic(args.out, text + "\n")


if __name__ == "__main__":
    main()
