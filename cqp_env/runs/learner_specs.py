"""Each learner's tuned spec under each loss: the file `cqp-env tune-learners` writes (shipped as
`cqp_env/runs/learners.yaml`), read by the leaderboard and Chapter 4 so that every learner in a table runs
with the same tuning budget (docs/design.md "Fair comparisons"), never one tuned learner against defaults.

The file: `provenance` (how the specs were found) and `losses: {loss name: {digest, learners: {learner:
{spec, best_value, defaults_value, held_out}}}}`. A loss's entry holds only while its weights are the ones the
specs were tuned under (the digest): a loss file tuned again makes its learners' specs stale.
"""
from __future__ import annotations

from pathlib import Path

import yaml

from cqp_env.crf.loss_file import resolve_loss

LEARNERS_PATH = Path(__file__).resolve().parent / "learners.yaml"


def read_learner_specs(path=LEARNERS_PATH) -> dict:
    """The file's mapping ({} when it does not exist); a malformed file is a ValueError naming it and the field."""
    path = Path(path)
    if not path.exists():
        return {}
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise ValueError(f"{path}: not valid YAML ({getattr(error, 'problem', error)})") from None
    losses = data.get("losses") if isinstance(data, dict) else None
    if not isinstance(losses, dict):
        raise ValueError(f"{path}: a learner-spec file is a mapping with `losses: {{loss: {{digest, learners}}}}`, "
                         f"got {data!r:.80}")
    for loss, entry in losses.items():
        if not (isinstance(entry, dict) and isinstance(entry.get("learners"), dict) and "digest" in entry):
            raise ValueError(f"{path}: losses.{loss} must hold `digest` and `learners`, got {entry!r:.80}")
        for learner, row in entry["learners"].items():
            if not (isinstance(row, dict) and isinstance(row.get("spec"), str)):
                raise ValueError(f"{path}: losses.{loss}.learners.{learner}.spec must be a learner spec, "
                                 f"got {row!r:.80}")
    return data


def tuned_specs(loss: str, path=LEARNERS_PATH) -> dict:
    """{learner: spec} tuned under `loss`, or {} when none were (or the loss's weights changed since)."""
    entry = read_learner_specs(path).get("losses", {}).get(loss)
    if not entry or entry["digest"] != resolve_loss(loss).digest:
        return {}
    return {learner: row["spec"] for learner, row in entry["learners"].items()}


def short_labels(specs) -> dict:
    """{spec: a short label for tables and legends}: a plain name stays; a spec `cqp-env tune-learners` chose
    (under any loss of the file) is 'name (tuned)', any other spec with hyperparameters 'name (custom)'. Specs
    that would share a label keep their full text. The full spec stays in the results' JSON."""
    tuned = {row["spec"] for entry in read_learner_specs().get("losses", {}).values()
             for row in entry["learners"].values()}
    short = {spec: spec if ":" not in spec else
             f"{spec.split(':')[0]} ({'tuned' if spec in tuned else 'custom'})" for spec in specs}
    taken = [label for label in short.values()]
    return {spec: label if taken.count(label) == 1 else spec for spec, label in short.items()}
