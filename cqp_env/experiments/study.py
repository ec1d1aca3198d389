"""An experiment's stored data: where it lives, the conditions it ran under, and when two results are the same."""
from __future__ import annotations

import json
import math
import os
import platform
import time
from pathlib import Path

from cqp_env.core.storage import write_text_atomic

REPO = Path(__file__).resolve().parents[2]
RESULTS = REPO / "docs" / "results"
CONDITIONS = "conditions"  # the data's entry that no comparison reads: machine, load, seconds, date
REL_TOL = 1e-9  # floats of a rerun on another machine may differ in their last bits, not more


def data_path(name: str, quick: bool = False) -> Path:
    """docs/results/NAME.json, or NAME.quick.json for the quick variant."""
    return RESULTS / f"{name}{'.quick' if quick else ''}.json"


def conditions(started: float) -> dict:
    """The machine and its load now, and the wall seconds since `started` (time.perf_counter)."""
    return {"machine": platform.machine(), "processor": platform.processor() or platform.machine(),
            "cpus": os.cpu_count(), "load_average": [round(x, 2) for x in os.getloadavg()],
            "seconds": round(time.perf_counter() - started, 1), "date": time.strftime("%Y-%m-%d")}


def write_data(path: Path, data: dict) -> Path:
    """The data as indented JSON, keys in the order the experiment gave them."""
    return write_text_atomic(path, json.dumps(data, indent=1, ensure_ascii=False) + "\n")


def read_data(path: Path) -> dict:
    """The stored data of an experiment; a missing file names the command that writes it."""
    if not path.exists():
        raise FileNotFoundError(f"{path}: no stored data; `cqp-env experiment {path.name.split('.')[0]}"
                                f"{' --quick' if path.name.endswith('.quick.json') else ''}` writes it")
    return json.loads(path.read_text())


def differences(stored, fresh, where: str = "") -> list:
    """Where two results differ ('a/b/3: 0.71 != 0.70'), the conditions left out, floats to REL_TOL."""
    if isinstance(stored, dict) and isinstance(fresh, dict):
        keys = [k for k in dict.fromkeys([*stored, *fresh]) if k != CONDITIONS]
        return [line for k in keys for line in
                (differences(stored[k], fresh[k], f"{where}/{k}") if k in stored and k in fresh else
                 [f"{where}/{k}: only in the {'stored' if k in stored else 'fresh'} result"])]
    if isinstance(stored, list) and isinstance(fresh, list):
        if len(stored) != len(fresh):
            return [f"{where}: {len(stored)} entries stored, {len(fresh)} now"]
        return [line for i, (a, b) in enumerate(zip(stored, fresh)) for line in differences(a, b, f"{where}/{i}")]
    if isinstance(stored, float) or isinstance(fresh, float):
        same = (isinstance(stored, (int, float)) and isinstance(fresh, (int, float))
                and (math.isclose(stored, fresh, rel_tol=REL_TOL) or (math.isnan(stored) and math.isnan(fresh))))
        return [] if same else [f"{where or '/'}: {stored!r} stored, {fresh!r} now"]
    return [] if stored == fresh else [f"{where or '/'}: {stored!r} stored, {fresh!r} now"]
