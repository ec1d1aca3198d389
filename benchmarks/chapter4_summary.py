"""The summary of a `cqp-env reproduce --chapter 4` output for docs and notes: Table 4.2's F1 gains beside the
thesis's, Figure 4.9's recovery table, every other item's sentence on agreement and the leaderboard's verdicts,
all read from the JSON and Markdown that `reproduce` wrote.

    python benchmarks/chapter4_summary.py out/reproduce-20
"""
import argparse
import json
from pathlib import Path


def f1_gains(table: dict) -> str:
    """Table 4.2: F1 online − fixed per drive and loss (paired, 95 % t), the thesis's gain beside."""
    losses = table["loss_names"]
    lines = ["| drive | " + " | ".join(f"F1 online − fixed ({loss})" for loss in losses) + " | thesis (KITTI) |",
             "|---|" + "---|" * (len(losses) + 1)]
    for drive, entry in table["drives"].items():
        cells = [f"{g['difference']:+.3f} ± {g['interval']:.3f}" for g in
                 (entry["losses"][loss]["gain"]["f1"] for loss in losses)]
        lines.append(f"| {drive} | " + " | ".join(cells) + f" | {entry['thesis']['f1']['gain']:+.3f} |")
    return "\n".join(lines)


def recovery_table(folder: Path) -> str:
    """Figure 4.9's table, as `reproduce` wrote it (the last table of figure_4_9.md)."""
    text = (folder / "figure_4_9.md").read_text()
    return text[text.rindex("| loss | fixed Θ"):].strip()


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("out", type=Path, help="the folder given to reproduce --out")
    args = parser.parse_args()
    folder = args.out / "chapter4"
    table = json.loads((folder / "table_4_2.json").read_text())
    print("Table 4.2, F1 (mean ± 95 % over the worlds, paired):\n\n" + f1_gains(table) + "\n\n" + table["agreement"])
    print("\nFigure 4.9, recovery after the switch:\n\n" + recovery_table(folder) + "\n")
    for name, title in (("table_4_3", "Table 4.3"), ("figure_4_2", "Figure 4.2"), ("figure_4_6", "Figure 4.6"),
                        ("figure_4_8", "Figure 4.8"), ("figure_4_10", "Figure 4.10")):
        print(f"- {title}: " + json.loads((folder / f"{name}.json").read_text())["agreement"])
    board = json.loads((args.out / "leaderboard.json").read_text())["scenarios"]
    print("\nLeaderboard (recovery after the switch):\n")
    for scenario, entry in board.items():
        room, half = entry["headroom"]
        print(f"- {scenario} (oracle headroom {100 * room:.1f} ± {100 * half:.1f} points): "
              + " ".join(entry["verdict"].values()))


if __name__ == "__main__":
    main()
