"""Chapter 4's items as Markdown: ours over worlds from the per-world values as `format_interval` prints them
(mean ± 95 % CI (t), the values themselves below three worlds; levels unpaired, differences paired by world
with their verdict), the thesis's value in brackets, the oracle row, and each item's sentence on agreement."""
from __future__ import annotations

from cqp_env.reproduce.cells import DELTA, MACRO, cell
from cqp_env.reproduce.chapter4.items import cells_decided


def _gain(entry) -> str:
    """A paired difference's cell: its per-world differences as `cell` prints them, then its verdict."""
    return " ".join(filter(None, (cell(entry["per_seed"], signed=True), entry.get("verdict"))))


def decided_line(entries) -> str:
    """The line under a table of paired cells: how many are decided, at which δ."""
    return (f"Paired cells (differences over the same worlds, 95 % CI (t), δ = {DELTA:g}, each cell its own "
            f"comparison): {cells_decided(entries)}.")


def table_4_2_markdown(table: dict, about: str) -> str:
    """Per drive and loss: fixed / online / online − fixed for each metric, the thesis's in brackets."""
    lines = [about, "", "| drive | loss | row | " + " | ".join(MACRO) + " | pixel accuracy |",
             "|---|---|---|" + "---|" * (len(MACRO) + 1)]
    for drive, entry in table["drives"].items():
        thesis = entry["thesis"]
        for loss, rows in entry["losses"].items():
            for name, label in (("fixed", "fixed Θ (CQP)"), ("online", "online CQP")):
                r = rows[name]
                cells = [cell(r["per_seed"][k]) + (f" ({thesis[k][name]:.3f})" if thesis else "") for k in MACRO]
                lines.append(f"| {drive} | {loss} | {label} | " + " | ".join(cells)
                             + f" | {cell(r['per_seed']['pixel_accuracy'])} |")
            cells = [_gain(rows["gain"][k]) + (f" ({thesis[k]['gain']:+.3f})" if thesis else "") for k in MACRO]
            lines.append(f"| {drive} | {loss} | online − fixed (paired) | " + " | ".join(cells)
                         + f" | {_gain(rows['gain']['pixel_accuracy'])} |")
        o = entry["oracle"]["per_seed"]
        lines.append(f"| {drive} | — | oracle Θ (hindsight) | — | — | — | {cell(o['oracle_macro_f1'])} "
                     f"| {cell(o['oracle_accuracy'])} |")
    gains = [g for entry in table["drives"].values() for rows in entry["losses"].values() for g in rows["gain"].values()]
    return "\n".join(lines + ["", decided_line(gains), "", table["agreement"]])


def table_4_3_markdown(table: dict, about: str) -> str:
    """Per class of drive_0093 and loss: fixed / online for each metric, the thesis's in brackets."""
    lines = [about, "", "| class | loss | " + " | ".join(f"{k} fixed | {k} online" for k in MACRO) + " |",
             "|---|---|" + "---|" * (2 * len(MACRO))]
    for name, entry in table["classes"].items():
        for loss, rows in entry["losses"].items():
            cells = []
            for k in MACRO:
                for which in ("fixed", "online"):
                    r = rows[which]
                    cells.append(f"{cell(r['per_seed'][k])} ({entry['thesis'][k][which]:.3f})")
            lines.append(f"| {name} | {loss} | " + " | ".join(cells) + " |")
    return "\n".join(lines + ["", table["agreement"]])


def figure_summary_markdown(title: str, about: str, thesis: str, agreement: str, figure: str) -> str:
    """A figure's section: what was run, the thesis's statement, ours, and the image."""
    return f"## {title}\n\n{about}\n\nThesis: {thesis}\n\n{agreement}\n\n![{title}]({figure})"


def figure_4_9_markdown(data: dict) -> str:
    """Recovery (mean accuracy over the frames after the switch) of each learner and loss, and the oracle's."""
    lines = ["| loss | fixed Θ | partial online | online | online − fixed | online − partial |", "|---|---|---|---|---|---|"]
    for loss, entry in data["losses"].items():
        r, d = entry["recovery"], entry["differences"]
        lines.append(f"| {loss} | " + " | ".join(cell(r[n]["per_seed"]["recovery"]) for n in ("fixed", "partial", "online"))
                     + f" | {_gain(d['online-fixed'])} | {_gain(d['online-partial'])} |")
    lines.append(f"| oracle Θ (hindsight) | {cell(data['oracle']['recovery_per_seed'])} | | | | |")
    shown = [e["differences"][k] for e in data["losses"].values() for k in ("online-fixed", "online-partial")]
    return "\n".join(lines + ["", decided_line(shown)])


def figure_4_10_markdown(data: dict) -> str:
    """Accuracy and macro F1 per B and loss, fixed Θ and the oracle beside."""
    bs = list(next(iter(data["losses"].values()))["B"])
    lines = ["| loss | metric | " + " | ".join(f"B = {b}" for b in bs) + " | fixed Θ | oracle Θ |",
             "|---|---|" + "---|" * (len(bs) + 2)]
    for loss, entry in data["losses"].items():
        for key in ("accuracy", "macro_f1"):
            lines.append(f"| {loss} | {key} | " + " | ".join(cell(entry["B"][b]["per_seed"][key]) for b in bs)
                         + f" | {cell(entry['fixed']['per_seed'][key])} | "
                         + cell(data["oracle"]["per_seed"][f"oracle_{key}"]) + " |")
    return "\n".join(lines)
