"""``import-graph``: the dependency diagram of ``exo_verify``, drawn at build time from its imports.

Usage (MyST)::

    ```{import-graph}
    ```

The import statements are read by :mod:`import_graph` (every one, those inside functions too).  Two parts
come out: an SVG arc diagram of the folders of the package, from the highest layer (``cli``) at the top
to the shared modules at the bottom, an arc from a folder to each folder it imports (right of the boxes
going down, left going up, within a layer), labelled with the number of module imports; and a table
naming every module with the modules of the package it imports.  Nothing
needs an external program (no Graphviz): the SVG is written here.
"""

from __future__ import annotations

from html import escape
from itertools import permutations

from docutils import nodes
from import_graph import folder_graph, layer, module_files, module_rows, short
from results_tables import make_table
from sphinx.util.docutils import SphinxDirective

ROW = 46          # vertical distance between two folders
BOX_HEIGHT = 30
MARGIN = 20
LEFT = 150        # room for the arcs of the imports that go up, left of the boxes
CHAR = 7.2        # width of a character of the 12 px sans-serif labels


def _label(folder: str, n: int) -> str:
    what = "shared modules" if folder == "exo_verify" else short(folder)
    return f"{what} ({n} module{'s' * (n != 1)})"


def _upward(order, counts) -> int:
    """Module imports that go from a folder to one drawn above it."""
    place = {f: i for i, f in enumerate(order)}
    return sum(n for (a, b), n in counts.items() if a in place and b in place and place[b] < place[a])


def _order(sizes: dict, counts: dict) -> list:
    """The folders from the highest layer to the lowest; within a layer, the order with the fewest
    imports that go up (all orders tried: a layer has a handful of folders)."""
    out = []
    for lay in sorted({layer(f) for f in sizes}, reverse=True):
        folders = sorted(f for f in sizes if layer(f) == lay)
        orders = permutations(folders) if len(folders) <= 7 else [folders]
        out += min(orders, key=lambda o: _upward(o, counts))
    return out


def _arc(ya: float, yb: float, x_side: float, count: int, span: int) -> str:
    """An arc from the side of one box to the side of another (right of the boxes going down, left going
    up), bulging out with the distance ``span`` in rows; its number of imports at its apex."""
    bulge = (18 + 26 * span) * (1 if x_side > LEFT else -1)
    path = f"M {x_side:.1f} {ya:.1f} Q {x_side + 2 * bulge:.1f} {(ya + yb) / 2:.1f} {x_side:.1f} {yb:.1f}"
    width = 0.8 + min(count, 40) / 12
    lx = x_side + bulge + (3 if bulge > 0 else -3)
    return (f'<path d="{path}" fill="none" stroke="#6b7d8f" stroke-width="{width:.2f}" '
            f'marker-end="url(#import-arrow)"/>'
            f'<text x="{lx:.1f}" y="{(ya + yb) / 2 + 4:.1f}" font-size="10" fill="#444" '
            f'text-anchor="{"start" if bulge > 0 else "end"}">{count}</text>')


def folder_svg() -> str:
    """The SVG drawing of the folders of the package and the imports between them (an arc diagram)."""
    sizes, counts = folder_graph()
    order = _order(sizes, counts)
    place = {f: i for i, f in enumerate(order)}
    box_w = max(len(_label(f, sizes[f])) for f in sizes) * CHAR + 24
    span_max = max(abs(place[a] - place[b]) for a, b in counts)
    width = LEFT + box_w + 18 + 26 * span_max + 30 + MARGIN
    height = 2 * MARGIN + ROW * (len(order) - 1) + BOX_HEIGHT
    y_top = {f: MARGIN + ROW * i for f, i in place.items()}
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0f}" height="{height:.0f}" '
             f'viewBox="0 0 {width:.0f} {height:.0f}" font-family="sans-serif" role="img" '
             f'aria-label="imports between the folders of exo_verify">',
             '<defs><marker id="import-arrow" viewBox="0 0 10 10" refX="9" refY="5" markerUnits="userSpaceOnUse" '
             'markerWidth="8" markerHeight="8" orient="auto"><path d="M 0 0 L 10 5 L 0 10 z" fill="#6b7d8f"/>'
             '</marker></defs>']
    # each arc leaves its box a little above the middle and arrives a little below it, so that the arcs
    # ending at a box do not hide the ones starting there
    for (a, b), count in sorted(counts.items(), key=lambda kv: -abs(place[kv[0][0]] - place[kv[0][1]])):
        down = place[b] > place[a]
        x_side = LEFT + box_w if down else LEFT
        ya = y_top[a] + BOX_HEIGHT / 2 - 5
        yb = y_top[b] + BOX_HEIGHT / 2 + 5
        parts.append(_arc(ya, yb, x_side, count, abs(place[a] - place[b])))
    for f in order:
        y = y_top[f]
        parts.append(f'<rect x="{LEFT}" y="{y}" width="{box_w:.1f}" height="{BOX_HEIGHT}" rx="5" '
                     f'fill="#eef3f8" stroke="#35608a"/>'
                     f'<text x="{LEFT + 10}" y="{y + BOX_HEIGHT / 2 + 4:.1f}" font-size="12">'
                     f'{escape(_label(f, sizes[f]))}</text>'
                     f'<text x="{LEFT + box_w - 8:.1f}" y="{y + BOX_HEIGHT / 2 + 4:.1f}" font-size="10" '
                     f'fill="#888" text-anchor="end">layer {layer(f)}</text>')
    parts.append("</svg>")
    return "".join(parts)


class ImportGraph(SphinxDirective):
    has_content = False

    def run(self):
        for path in module_files():
            self.env.note_dependency(str(path))
        drawing = nodes.raw("", folder_svg(), format="html")
        listing = make_table(["module", "layer", "imports (modules of exo_verify)"], module_rows(),
                             "Every module of exo_verify and the modules it imports")
        return [drawing, listing]


def setup(app):
    app.add_directive("import-graph", ImportGraph)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
