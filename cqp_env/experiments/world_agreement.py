"""Camera–laser agreement and determinism of the simulated world on the test stand-ins in calibration worlds
(docs/results/world_agreement.md; the calibrations' check that the world stays one world). Agreement: the share
of scan points projected into the image (depth > 1 m) that land on a pixel of their own class, over every
in-image point (class edges included: real KITTI scans agree with the hand labels on 91–93 % of them) and over
points at least 3 px inside a class region. Determinism: each frame built a second time by a fresh drive gives
identical image, labels and scan bytes."""
from __future__ import annotations

import numpy as np

from cqp_env.core.metrics import student_interval
from cqp_env.scenarios import WORLD_RANGES
# cqp_env.sources.synthetic is imported inside run(): it loads open3d, the simulated world's ray casting

SUMMARY = "the test stand-ins on calibration worlds: scan points on their own class, each frame built twice"
PAGE = "docs/results/world_agreement.md"
STAND_INS = ("drive-0021", "drive-0038", "drive-0043", "drive-0059", "drive-0071", "drive-0093", "drive-0095")
MARGIN = 3  # px: a point this far inside a class region is off the edges the two sensors' parallax blurs
# world seeds are calibration worlds (WORLD_RANGES["calibration"] + offset): the calibrations' own check
PARAMETERS = {
    "full": {"stand_ins": list(STAND_INS), "worlds": "calibration", "world_offsets": [0], "frames": [10]},
    "quick": {"stand_ins": ["drive-0093"], "worlds": "calibration", "world_offsets": [0], "frames": [0]},
}


def run(parameters: dict, workdir=None) -> dict:
    """{"parameters", "frames": one entry per stand-in, world and frame: {"stand_in", "world", "frame", "all",
    "interior", "identical"}} (in memory: nothing goes to `workdir`)."""
    from cqp_env.sources.synthetic import SyntheticDrive

    p = parameters
    frames = []
    for stand_in in p["stand_ins"]:
        for world in (WORLD_RANGES[p["worlds"]] + offset for offset in p["world_offsets"]):
            for index in p["frames"]:
                frame = SyntheticDrive(stand_in, seed=world).frame(index)
                again = SyntheticDrive(stand_in, seed=world).frame(index)
                identical = all(getattr(frame, k).tobytes() == getattr(again, k).tobytes()
                                for k in ("image", "labels", "points", "point_labels"))
                every, interior = agreement(frame)
                frames.append({"stand_in": stand_in, "world": world, "frame": index, "all": every,
                               "interior": interior, "identical": identical})
    return {"parameters": parameters, "frames": frames}


def agreement(frame) -> tuple[float, float]:
    """(every in-image point, points ≥ MARGIN px inside a class region): the share on a pixel of their own class."""
    labels = frame.labels
    h, w = labels.shape
    uv, depth = frame.calib.velo_to_image(frame.points[:, :3].astype(np.float64))
    u, v = np.round(uv[:, 0]).astype(int), np.round(uv[:, 1]).astype(int)
    inside = (depth > 1) & (u >= MARGIN) & (u < w - MARGIN) & (v >= MARGIN) & (v < h - MARGIN)
    u, v, own = u[inside], v[inside], frame.point_labels[inside]
    hit = labels[v, u] == own
    window = np.stack([labels[v + dv, u + du] for dv in range(-MARGIN, MARGIN + 1)
                       for du in range(-MARGIN, MARGIN + 1)])
    interior = np.all(window == window[0], axis=0)
    return float(hit.mean()), float(hit[interior].mean())


def blocks(data: dict) -> dict:
    """One row per stand-in and frame, then the mean ± 95 % t over frames and whether every frame was identical."""
    rows = data["frames"]
    lines = ["| stand-in | world | frame | all in-image points | ≥ 3 px inside a class region | built twice: identical |",
             "|---|---|---|---|---|---|"]
    lines += [f"| {r['stand_in']} | {r['world']} | {r['frame']} | {r['all']:.3f} | {r['interior']:.3f} | "
              f"{'yes' if r['identical'] else '**no**'} |" for r in rows]
    cells = []
    for key in ("all", "interior"):
        mean, half = student_interval([r[key] for r in rows])
        cells.append(f"{mean:.3f} ± {half:.3f} (min {min(r[key] for r in rows):.3f})")
    same = "yes" if all(r["identical"] for r in rows) else "**no**"
    lines.append(f"| **mean ± 95 % t, n = {len(rows)}** | | | {cells[0]} | {cells[1]} | {same} |")
    return {"agreement": "\n".join(lines)}
