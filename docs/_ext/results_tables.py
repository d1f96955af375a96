"""``results-tables``: the tables of the results page, built from ``benchmarks/results/*.json`` at build time.

Usage (MyST)::

    ```{results-tables} verify.json
    ```

Each list of records becomes a table (one row a record, nested records flattened to ``a.b`` columns); the
scalar figures of the file become one two-column table.  Columns of long texts (the basis of a verdict)
are left out of the record tables; the JSON file holds them.  Nothing is typed: re-running a benchmark and
rebuilding the manual updates the page.
"""

from __future__ import annotations

import json
from pathlib import Path

from docutils import nodes
from sphinx.util.docutils import SphinxDirective

RESULTS = Path(__file__).resolve().parents[2] / "benchmarks" / "results"
#: figures that describe when or where a file was written, not what was measured
SKIPPED = {"date", "benchmark"}
#: a column of a record table whose texts are longer than this is left out (the JSON keeps it)
LONG_TEXT = 40


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, (list, tuple)):
        return ", ".join(_fmt(x) for x in v)
    if isinstance(v, dict):
        return "; ".join(f"{k}={_fmt(x)}" for k, x in v.items())
    return str(v)


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if k in SKIPPED:
            continue
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def make_table(header: list[str], rows: list[list[str]], title: str) -> nodes.table:
    table = nodes.table()
    table += nodes.title(text=title)
    group = nodes.tgroup(cols=len(header))
    table += group
    for _ in header:
        group += nodes.colspec(colwidth=1)
    head = nodes.thead()
    group += head
    body = nodes.tbody()
    group += body
    for target, cells in ((head, [header]), (body, rows)):
        for cells_row in cells:
            row = nodes.row()
            for c in cells_row:
                entry = nodes.entry()
                entry += nodes.paragraph(text=c)
                row += entry
            target += row
    return table


def tables_of(data: dict, name: str) -> list[nodes.table]:
    """The tables of one results file: its lists of records, then its scalar figures."""
    out, scalars = [], {}

    def walk(d: dict, path: str):
        for k, v in d.items():
            if k in SKIPPED:
                continue
            where = f"{path}{k}"
            if isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
                recs = [r for r in (_flat(x) for x in v) if sum(x not in (None, "") for x in r.values()) > 1]
                cols = [c for c in dict.fromkeys(c for r in recs for c in r)
                        if not any(isinstance(r.get(c), str) and len(r[c]) > LONG_TEXT for r in recs)]
                out.append(make_table(cols, [[_fmt(r.get(c, "")) for c in cols] for r in recs], f"{name}: {where}"))
            elif isinstance(v, dict):
                walk(v, where + ".")
            else:
                scalars[where] = v

    walk(data, "")
    if scalars:
        out.append(make_table(["figure", "value"], [[k, _fmt(v)] for k, v in scalars.items()], f"{name}: figures"))
    return out


class ResultsTables(SphinxDirective):
    required_arguments = 1

    def run(self):
        path = RESULTS / self.arguments[0]
        self.env.note_dependency(str(path))
        return tables_of(json.loads(path.read_text(encoding="utf-8")), self.arguments[0])


def setup(app):
    app.add_directive("results-tables", ResultsTables)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
