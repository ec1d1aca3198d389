"""DIR/index.html: one page linking every table, figure and data file the chapters wrote under DIR, figures shown
inline and Markdown tables as text, so a reader opens one file to see what exists."""
from __future__ import annotations

import html
from pathlib import Path

from cqp_env.core.storage import write_text_atomic

SHOWN = (".md", ".json", ".png", ".csv")


def listed_files(out) -> list:
    """Files under `out` worth linking (tables, figures, data), skipping hidden folders such as caches."""
    out = Path(out)
    files = [p for p in sorted(out.rglob("*")) if p.is_file() and p.suffix in SHOWN
             and not any(part.startswith(".") for part in p.relative_to(out).parts)]
    return files


def write_index(out) -> Path:
    """Write `out`/index.html over what exists under `out`, grouped by top folder (chapter3, chapter4, …)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    groups = {}
    for path in listed_files(out):
        relative = path.relative_to(out)
        groups.setdefault(relative.parts[0] if len(relative.parts) > 1 else ".", []).append(relative)
    parts = ["<!doctype html><html><head><meta charset='utf-8'><title>cqp-env reproduce</title>",
             "<style>body{font-family:sans-serif;max-width:1100px;margin:auto}pre{background:#f4f4f4;"
             "padding:8px;overflow-x:auto}img{max-width:100%}</style></head><body>",
             "<h1>cqp-env reproduce</h1>"]
    if not groups:
        parts.append("<p>Nothing has been written yet.</p>")
    for group, files in groups.items():
        parts.append(f"<h2>{html.escape(group)}</h2><ul>")
        parts += [f"<li><a href='{html.escape(str(f))}'>{html.escape(str(f))}</a></li>" for f in files]
        parts.append("</ul>")
        for f in files:
            if f.suffix == ".png":
                parts.append(f"<h3>{html.escape(str(f))}</h3><img src='{html.escape(str(f))}'>")
            elif f.suffix == ".md":
                parts.append(f"<h3>{html.escape(str(f))}</h3><pre>{html.escape((out / f).read_text())}</pre>")
    parts.append("</body></html>")
    return write_text_atomic(out / "index.html", "\n".join(parts))
