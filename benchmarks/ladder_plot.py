"""The severity ladder as a plot: headroom after the switch and each learner's recovery against severity.

Reads the results of `cqp-env sweep` and `cqp-env oracle` on the ladder scenarios (one results folder per
rung, `<name>[.<worlds>]/`), takes each learner's `recovery` and the oracle − Θ = 1 accuracy of the segment
after the switch, per run seed (world), and plots means with 95 % intervals over worlds.

    .venv/bin/python benchmarks/ladder_plot.py out/ladder/results --rungs ladder_025:0.25 ladder_050:0.5 \
        ladder_075:0.75 ladder_100:1.0 --out out/ladder/ladder.png
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from cqp_env.core.metrics import student_interval


def rung_figures(folder: Path):
    """({learner: [recovery per seed]}, [headroom after the switch per seed]) of one rung's results folder."""
    recovery = {}
    for path in sorted(folder.glob("*__seed*.json")):
        if path.name.startswith("oracle"):
            continue
        summary = json.loads(path.read_text())
        recovery.setdefault(summary["learner"], []).append(summary["recovery"])
    headroom = []
    for path in sorted(folder.glob("oracle*__seed*.json")):
        after = json.loads(path.read_text())["segments"][-1]
        headroom.append(after["oracle"]["accuracy"] - after["frozen"]["accuracy"])
    return recovery, headroom


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("results", help="results folder of the sweep")
    parser.add_argument("--rungs", nargs="+", required=True, metavar="NAME:SEVERITY",
                        help="scenario name (folder prefix) and its severity")
    parser.add_argument("--out", required=True, help="PNG to write (a JSON of the figures goes beside it)")
    args = parser.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    severities, table = [], []
    for rung in args.rungs:
        name, _, severity = rung.partition(":")
        folders = sorted(Path(args.results).glob(f"{name}*"))
        if not folders:
            raise SystemExit(f"no results folder {name}* under {args.results}")
        recovery, headroom = rung_figures(folders[0])
        severities.append(float(severity))
        table.append({"scenario": folders[0].name, "severity": float(severity),
                      "recovery": {k: student_interval(v) for k, v in recovery.items()},
                      "headroom": student_interval(headroom) if headroom else None, "seeds": len(headroom)})
    figure, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    if all(row["headroom"] for row in table):
        mean, half = np.array([row["headroom"] for row in table]).T
        left.errorbar(severities, mean, yerr=half, marker="o", capsize=3, color="black")
    left.set(xlabel="dusk severity", ylabel="oracle − Θ = 1 accuracy after the switch", title="headroom")
    for learner in sorted(table[0]["recovery"]):
        mean, half = np.array([row["recovery"][learner] for row in table]).T
        right.errorbar(severities, mean, yerr=half, marker="o", capsize=3, label=learner)
    right.set(xlabel="dusk severity", ylabel="mean accuracy after the switch", title="recovery")
    right.legend()
    figure.suptitle(f"dusk ladder: mean ± 95 % over {table[0]['seeds']} worlds")
    figure.tight_layout()
    figure.savefig(args.out, dpi=120)
    Path(args.out).with_suffix(".json").write_text(json.dumps(table, indent=1))
    for row in table:
        cells = "  ".join(f"{k} {m:.3f} ± {h:.3f}" for k, (m, h) in sorted(row["recovery"].items()))
        headroom = "—" if row["headroom"] is None else f"{row['headroom'][0]:+.3f} ± {row['headroom'][1]:.3f}"
        print(f"severity {row['severity']:.2f}: headroom {headroom};  recovery {cells}")
    print(f"plot -> {args.out}")


if __name__ == "__main__":
    main()
