"""What the simulated world's generic profiles show (docs/results/profile_shares.md; docs/simulated-world.md
"Profiles"): each class's share of the labelled pixels and the mean image colour over frames of one drive, the
scan at a coarse resolution (it is not measured here)."""
from __future__ import annotations

import numpy as np

from cqp_env.core.classes import CLASS_NAMES, N_CLASSES
# cqp_env.sources.synthetic is imported inside run(): it loads open3d, the simulated world's ray casting

SUMMARY = "class shares of the pixels and mean colour of the simulated world's generic profiles, seven frames each"
PAGE = "docs/results/profile_shares.md"
# an illustrative fixed world (docs/design.md "World seeds": below 1000), frames 0, 50, …, 300 of its drive
PARAMETERS = {
    "full": {"profiles": ["urban-traffic", "pedestrian-zone", "residential", "rural", "training"], "seed": 3,
             "frames": [0, 50, 100, 150, 200, 250, 300], "scan_resolution_deg": 5.0},
    "quick": {"profiles": ["urban-traffic"], "seed": 3, "frames": [0], "scan_resolution_deg": 5.0},
}


def run(parameters: dict, workdir=None) -> dict:
    """{"parameters", "profiles": {profile: {"shares": per class, "mean_rgb"}}} (in memory: nothing goes to
    `workdir`)."""
    from cqp_env.sources.synthetic import SyntheticDrive

    p, profiles = parameters, {}
    for name in p["profiles"]:
        drive = SyntheticDrive(name, seed=p["seed"], horizontal_resolution_deg=p["scan_resolution_deg"])
        frames = [drive.frame(i) for i in p["frames"]]
        labels = np.concatenate([f.labels.ravel() for f in frames])
        shares = np.bincount(labels, minlength=N_CLASSES)[:N_CLASSES] / labels.size
        rgb = np.concatenate([f.image.reshape(-1, 3) for f in frames]).mean(axis=0)
        profiles[name] = {"shares": dict(zip(CLASS_NAMES, shares.tolist())), "mean_rgb": rgb.tolist()}
    return {"parameters": parameters, "profiles": profiles}


def blocks(data: dict) -> dict:
    """One row per profile: every class's pixel share, then the mean RGB."""
    lines = ["| profile | " + " | ".join(CLASS_NAMES) + " | mean RGB |", "|---" * (N_CLASSES + 2) + "|"]
    for name, found in data["profiles"].items():
        lines.append(f"| `{name}` | " + " | ".join(f"{found['shares'][c]:.3f}" for c in CLASS_NAMES) + " | "
                     + " ".join(f"{c:.0f}" for c in found["mean_rgb"]) + " |")
    return {"profiles": "\n".join(lines)}
