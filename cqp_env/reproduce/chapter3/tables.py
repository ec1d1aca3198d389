"""Chapter 3's tables as JSON-ready dicts and Markdown, the thesis's numbers beside ours."""
from __future__ import annotations

import numpy as np

from cqp_env.core.metrics import interval_label
from cqp_env.core.paired import decide
from cqp_env.reproduce.chapter3.inference import TABLE_METHODS
from cqp_env.reproduce.cells import DELTA, MACRO, TABLE_CLASSES, cell, interval_entry, plain
from cqp_env.reproduce.chapter3.thesis import METHOD_NAMES, TABLE_3_2, TABLE_3_3, TABLE_3_3_ORDER

COMPARED = (("cqp", "hop"), ("cqp", "qp"), ("cqp", "unary"))
TABLE_COLUMNS = ("precision", "recall", "accuracy", "f1", "f1_thesis", "pixel_accuracy")
COLUMNS_HEADER = ("precision | recall | accuracy (per class) | F1 (macro) | F1 (3.2) | pixel accuracy")


def share(value, form: str = ".0%") -> str:
    """A fraction as a percentage, or '—' when undefined."""
    return "—" if value is None else format(value, form)


def paired_differences(rows: dict) -> dict:
    """'cqp-hop' etc.: the per-seed F1 differences (every row is built over the same seeds, or frames, in one
    order; those where both are defined), their mean and Student-t 95 % interval, and `decide`'s verdict at
    δ = 0.01 F1 with its fields (verdict, low, high, n, wilcoxon_p, worlds_needed, …)."""
    result = {}
    for a, b in COMPARED:
        differences = [x - y for x, y in zip(rows[a]["per_seed"]["f1"], rows[b]["per_seed"]["f1"])
                       if x is not None and y is not None]
        mean, half = interval_entry(differences)
        result[f"{a}-{b}"] = {"f1_difference": mean, "f1_difference_interval": half,
                              "f1_difference_per_seed": plain(differences),
                              **decide(differences, delta=DELTA).as_dict()}
    return result


def verdict(differences: dict, unit: str = "worlds") -> str:
    """One sentence per comparison: the paired F1 differences over `unit` (worlds, or frames) as `format_interval`
    prints them (the values themselves below three), then the verdict of `core.paired.decide` (better, worse,
    equivalent within δ = 0.01 F1, undecided)."""
    words = []
    for key, value in differences.items():
        a, b = key.split("-")
        if value["f1_difference"] is None:
            continue
        values = value["f1_difference_per_seed"]
        words.append(f"{a.upper()} against {b.upper() if b != 'unary' else 'the unaries'} in F1 "
                     f"({cell(values, signed=True)}; {interval_label(len(values))} {unit}, paired): {value['verdict']}")
    return "; ".join(words) + "."


def agreement(methods: dict) -> str:
    """The sentence on agreement with the thesis's Table 3.2, in Table 3.2's own F1 (`f1_thesis`)."""
    ours = {m: methods[m]["f1_thesis"] for m in TABLE_METHODS if methods[m].get("f1_thesis") is not None}
    unary = ours.get("unary")
    crf = [m for m in TABLE_METHODS if m != "unary" and m in ours]
    lifts = [ours[m] - unary for m in crf] if unary is not None else []
    thesis_lifts = [TABLE_3_2[m]["f1_thesis"][0] - TABLE_3_2["unary"]["f1_thesis"][0] for m in crf]
    order = " > ".join(sorted(ours, key=ours.get, reverse=True))
    thesis_order = " > ".join(sorted(TABLE_3_2, key=lambda m: TABLE_3_2[m]["f1_thesis"][0], reverse=True))
    return (f"In Table 3.2's F1 (2·P̄·R̄/(P̄ + R̄)): the unary row is the calibration anchor (the stand-ins were "
            f"calibrated to bring their pLDA's macro F1 near the thesis's 0.593, which is this F1, not a macro F1; "
            f"here {unary:.3f}). The thesis's CRF methods lift it "
            f"over the unaries by {min(thesis_lifts):+.3f} to {max(thesis_lifts):+.3f}; ours by {min(lifts):+.3f} to "
            f"{max(lifts):+.3f}. Order here: {order}; in the thesis: {thesis_order}.")


def row_agreement(method: str, row: dict, unary: dict) -> str:
    """One sentence on what of a method's row agrees with Table 3.2: its F1 (3.2) and its lift over the unaries,
    each inside or outside our interval."""
    thesis = TABLE_3_2[method]["f1_thesis"][0]
    mean, half = row.get("f1_thesis"), row.get("f1_thesis_interval") or 0.0
    if mean is None:
        return f"{METHOD_NAMES[method]}: not scored."
    words = [f"{METHOD_NAMES[method]}: F1 (3.2) {cell(row['per_seed']['f1_thesis'])} against the thesis's "
             f"{thesis:.3f} ({'inside' if abs(mean - thesis) <= half else 'outside'} its 95 % t interval)"]
    if method != "unary" and unary.get("f1_thesis") is not None:
        lift, thesis_lift = mean - unary["f1_thesis"], thesis - TABLE_3_2["unary"]["f1_thesis"][0]
        same = "the same sign as" if np.sign(lift) == np.sign(thesis_lift) else "the opposite sign to"
        words.append(f"its lift over the unaries {lift:+.3f} has {same} the thesis's {thesis_lift:+.3f}")
    return "; ".join(words) + "."


def macro_cells(row: dict, thesis: dict | None = None) -> str:
    """A Table 3.2 row's cells: precision, recall, per-class accuracy, macro F1, F1 (3.2) and pixel accuracy, ours
    from the per-seed values, with the thesis's value in brackets where the thesis prints one (its F1 beside F1 (3.2))."""
    cells = []
    for k in TABLE_COLUMNS:
        text = cell(row["per_seed"].get(k))
        if thesis is not None and k in thesis:
            text += f" ({thesis[k][0]:.3f})"
        cells.append(text)
    return " | ".join(cells)


def table_3_2_markdown(table: dict) -> str:
    """Both protocols as Markdown, ours as mean ± 95 % CI (t) over worlds, the thesis's value in brackets."""
    lines = [f"Unaries: {table['unaries']}. Pairwise: contrast-sensitive (Eq. 3.5). Run seeds {table['seeds']}, "
             f"evaluation worlds {table['world_seeds']} of the stand-ins of drives {', '.join(table['drives'])}; "
             f"{table['frames_per_world']} frames per world; {interval_label(len(table['seeds']))} worlds "
             "(each world: the mean over drives of the macro scores of its pooled frames). "
             "Thesis (KITTI, Table 3.2) in brackets.", "",
             "**methods** — unit Θ for every method (the thesis's protocol)", "",
             "F1 (macro) is the mean of per-class F1s; F1 (3.2) is 2·P̄·R̄/(P̄ + R̄), what Table 3.2 prints as "
             "its F1, so the thesis's F1 stands beside it; accuracy is per-class binary accuracy (Table 3.2's column), "
             "pixel accuracy the overall one.", "",
             f"| method | {COLUMNS_HEADER} |", "|---|---|---|---|---|---|---|"]
    for method in TABLE_METHODS:
        row = table["methods"][method]
        name = METHOD_NAMES[method] + (" — calibration anchor" if method == "unary" else "")
        lines.append(f"| {name} | {macro_cells(row, TABLE_3_2[method])} |")
    unary = table["methods"]["unary"]
    lines += ["", table["agreement"], ""] + [f"- {row_agreement(m, table['methods'][m], unary)}" for m in TABLE_METHODS]
    lines += ["", "Paired over worlds, unit Θ: " + table["verdict"]["methods"], "",
              "**searched** — each method's best common pairwise weight (unary weight 1) on training worlds "
              f"{table['searched_on']['world_seeds']} of drives {', '.join(table['searched_on']['drives'])}", "",
              f"| method | pairwise weight | unary : pairwise | {COLUMNS_HEADER} | F1 at unit Θ |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for method in TABLE_METHODS:
        row, unit = table["searched"][method], table["methods"][method]
        lines.append(f"| {METHOD_NAMES[method]} | {row['pairwise_weight']:g} | {1 / row['pairwise_weight']:g} | "
                     f"{macro_cells(row)} | {cell(unit['per_seed']['f1'])} |")
    lines += ["", "Paired over worlds, searched weights: " + table["verdict"]["searched"], ""]
    return "\n".join(lines)


def table_3_3(rows: dict, searched_rows: dict) -> dict:
    """Table 3.3's JSON: per class, HOP and CQP under both protocols, the thesis's beside."""
    def strip(row):
        return {k: row[k] for k in row if k not in ("per_drive", "per_drive_per_seed")}

    return {"classes": {name: {"methods": {m: strip(rows[m][name]) for m in ("hop", "cqp")},
                               "searched": {m: strip(searched_rows[m][name]) for m in ("hop", "cqp")},
                               "thesis": {m: dict(zip(TABLE_3_3_ORDER, TABLE_3_3[name][m])) for m in ("hop", "cqp")}}
                        for name in TABLE_CLASSES}}


def table_3_3_markdown(table: dict, protocol: str = "methods") -> str:
    """Per class, HOP and CQP side by side, ours over worlds as `format_interval` prints them, the thesis's in
    brackets."""
    head = " | ".join(f"{k} HOP | {k} CQP" for k in MACRO)
    lines = [f"Run seeds {table['seeds']}, evaluation worlds {table['world_seeds']}; {interval_label(len(table['seeds']))} "
             "worlds (each world: the mean over drives); thesis (KITTI, Table 3.3) in brackets.", "",
             f"| class | {head} |", "|---|" + "---|" * (2 * len(MACRO))]
    for name, entry in table["classes"].items():
        cells = []
        for k in MACRO:
            for m in ("hop", "cqp"):
                row = entry[protocol][m]
                cells.append(f"{cell(row['per_seed'][k])} ({entry['thesis'][m][k]:.3f})")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def grid_markdown(values: dict, chosen: dict, worlds) -> str:
    """The grid search: training-world macro F1 per method and weight ({method: {weight: [F1 per world]}}) over
    the worlds, the chosen weight (the highest mean) in bold."""
    weights = sorted({w for points in values.values() for w in points}, reverse=True)
    lines = [f"Macro F1 over training worlds {worlds}, {interval_label(len(worlds))} worlds (unary weight 1; the "
             "chosen weight, the highest mean, in bold).", "",
             "| method | " + " | ".join(f"w = {w:g}" for w in weights) + " |", "|---|" + "---|" * len(weights)]
    for method, points in values.items():
        lines.append(f"| {method} | " + " | ".join(
            (f"**{cell(points[w])}**" if chosen.get(method) == w else cell(points[w])) if w in points else "—"
            for w in weights) + " |")
    return "\n".join(lines)


def energy_markdown(energy: dict) -> str:
    """The energy-domination measurements as Markdown."""
    lines = ["**Tiny random problems** (16 superpixels, ≤ 7 reduced nodes; accuracy against the planted truth, "
             "mean over problems):", "",
             "| pairwise weight | unary | CQP | α-expansion (hard groups) | exact MAP | CQP more accurate than MAP | "
             "less accurate | CQP objective / MAP | α-expansion = exact |", "|---|---|---|---|---|---|---|---|---|"]
    for weight, entry in energy["tiny"].items():
        s = entry["summary"]
        a = s["accuracy"]
        lines.append(f"| {weight} | {a['unary']:.3f} | {a['cqp']:.3f} | {a['map']:.3f} | {a['exact']:.3f} | "
                     f"{s['cqp_better']:.0%} | {s['cqp_worse']:.0%} | {s['cqp_objective_ratio']:.3f} | "
                     f"{s['map_is_exact']:.0%} |")
    lines += ["", f"**Evaluation frames** (the frames of Table 3.2; F1 and accuracy, {interval_label(len(energy['seeds']))} "
              "worlds):", "",
              "| protocol | pairwise weight | CQP F1 | MAP F1 | CQP accuracy | MAP accuracy | frames where MAP objective ≥ CQP's | "
              "MAP objective gain |", "|---|---|---|---|---|---|---|---|"]
    for row in energy["frames"]:
        lines.append(f"| {row['protocol']} | {row['weight']:g} | " + " | ".join(
                     cell(row[f"{k}_per_seed"]) for k in ("cqp_f1", "map_f1", "cqp_accuracy", "map_accuracy")) + " | "
                     f"{share(row['objective']['map_objective_at_least_cqp'])} | "
                     f"{share(row['objective']['map_objective_gain'], '+.1%')} |")
    return "\n".join(lines)

