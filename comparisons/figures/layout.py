"""No two pieces of text of a figure overlap: the check, and its record beside the figures.

:func:`overlaps` draws a figure and returns every pair of texts whose boxes intersect: titles,
axis labels, tick labels, annotations, legend entries, colour-bar labels, suptitles, anything
matplotlib draws as text, plus the frame of each legend against every text outside that legend.
Only what is actually drawn counts (the draw is watched), so invisible texts and the labels of
ticks outside the view do not. Boxes are the texts' window extents, axis-aligned (a rotated
label counts by the box around it).

Every figure saved through :func:`comparisons.figures.common.save` (and the GIF's last frame) is
checked, and the result goes to ``<out_dir>/.layout.json`` (``{file name: [[text, text], ...]}``)
so the test of ``broken-ice figures --quick`` reads it without drawing anything twice; a figure
with overlapping text is also named on stderr.
"""

from __future__ import annotations

import json
import sys
from contextlib import contextmanager
from pathlib import Path

from matplotlib.legend import Legend
from matplotlib.text import Text
from matplotlib.transforms import Bbox

RECORD = ".layout.json"
#: Boxes must intersect by more than this (pixels at the figure's dpi) in both directions.
TOLERANCE_PX = 0.5


@contextmanager
def _watch():
    """Record the texts and legends that draw themselves while the block runs."""
    texts, legends = [], []
    text_draw, legend_draw = Text.draw, Legend.draw

    def draw_text(self, renderer):
        if self.get_visible() and self.get_text().strip():
            texts.append(self)
        return text_draw(self, renderer)

    def draw_legend(self, renderer):
        if self.get_visible():
            legends.append(self)
        return legend_draw(self, renderer)

    Text.draw, Legend.draw = draw_text, draw_legend
    try:
        yield texts, legends
    finally:
        Text.draw, Legend.draw = text_draw, legend_draw


def overlaps(fig, drawn=None) -> list[tuple[str, str]]:
    """Pairs of texts of ``fig`` (or the legend frame and a text) whose boxes intersect.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    drawn : (texts, legends), optional
        What a draw at the figure's own dpi recorded (:func:`_watch`); by default the figure is
        drawn here.
    """
    if drawn is None:
        with _watch() as drawn:
            fig.canvas.draw()
    texts, legends = drawn
    renderer = fig.canvas.get_renderer()
    seen = {}
    for t in texts:  # a text drawn twice (a redraw) counts once
        seen.setdefault(id(t), t)
    # The text's own box: an annotation's window extent would include its arrow (a leader line
    # passing by a label is not two texts on top of each other).
    items = [(t, Text.get_window_extent(t, renderer)) for t in seen.values()]
    out = []
    for i in range(len(items)):
        a, ba = items[i]
        for b, bb in items[i + 1 :]:
            if _intersect(ba, bb):
                out.append((_describe(a), _describe(b)))
    for leg in {id(g): g for g in legends}.values():
        frame = leg.get_window_extent(renderer)
        own = {id(t) for t in leg.get_texts()} | {id(leg.get_title())}
        for t, box in items:
            if id(t) not in own and _intersect(frame, box):
                out.append((f"legend ({', '.join(x.get_text() for x in leg.get_texts())[:40]})", _describe(t)))
    return out


def _intersect(a, b) -> bool:
    return (min(a.x1, b.x1) - max(a.x0, b.x0) > TOLERANCE_PX) and (min(a.y1, b.y1) - max(a.y0, b.y0) > TOLERANCE_PX)


def _describe(t: Text) -> str:
    text = " ".join(t.get_text().split())
    return repr(text if len(text) <= 40 else text[:37] + "...")


def save_checked(fig, path: Path, **kwargs) -> Path:
    """``fig.savefig(path)``, then :func:`record` (which draws the figure once more at its own
    dpi: the positions a save leaves behind are those of its dpi and tight box, and the labels'
    offsets are set in pixels, so they cannot be measured again at another dpi)."""
    fig.savefig(path, **kwargs)
    record(fig, path)
    return path


def record(fig, path: Path, drawn=None) -> list[tuple[str, str]]:
    """Check ``fig`` (saved as ``path``) and write the result into ``.layout.json`` beside it."""
    path = Path(path)
    found = overlaps(fig, drawn)
    book = path.parent / RECORD
    try:
        data = json.loads(book.read_text())
    except (OSError, ValueError):
        data = {}
    data[path.name] = [list(p) for p in found]
    tmp = book.with_name(book.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
    tmp.replace(book)
    if found:
        print(
            f"broken-ice: layout: {path.name}: {len(found)} overlapping text pairs, e.g. "
            f"{found[0][0]} and {found[0][1]}",
            file=sys.stderr,
        )
    return found


def read(out_dir: Path) -> dict[str, list]:
    """``.layout.json`` of a figures folder (empty when there is none)."""
    try:
        return json.loads((Path(out_dir) / RECORD).read_text())
    except (OSError, ValueError):
        return {}


# -- placing labels ---------------------------------------------------------------------------------

#: Offsets (points) tried around a point, nearest first; each is tried at growing distances.
_DIRECTIONS = (
    (1, 0.3),
    (1, -1.3),
    (-1, 0.3),
    (-1, -1.3),
    (0, 1.2),
    (0, -2.2),
    (1, 1.5),
    (-1, 1.5),
    (1, -2.5),
    (-1, -2.5),
)
_RADII = (4.0, 10.0, 18.0, 28.0, 40.0)


def place_labels(ax, points, labels, fontsize: float = 7.0, **text_kw) -> list:
    """Annotate ``points`` (data coordinates) with ``labels`` where no label overlaps another,
    a marker or the axes' edges: around each point, offsets in ten directions at growing
    distances are tried and the first free one kept (the least crowded if none is free); a label
    moved away from its point gets a thin leader line. Returns the annotations.

    Call it after everything else of the axes is drawn; the labels do not take part in the
    figure's layout, so placing them does not move the panels.
    """
    fig = ax.figure
    fig.canvas.draw()  # settle the layout: the placement works in display coordinates
    renderer = fig.canvas.get_renderer()
    frame = ax.get_window_extent(renderer)
    to_px = fig.dpi / 72.0
    marks = [ax.transData.transform(p) for p in points]
    pad = 1.0 * to_px  # labels keep a point apart
    taken = [_box(x - 3 * to_px, y - 3 * to_px, x + 3 * to_px, y + 3 * to_px) for x, y in marks]
    if ax.get_legend() is not None:
        taken.append(ax.get_legend().get_window_extent(renderer))
    out = []
    for (x, y), p, label in sorted(zip(marks, points, labels), key=lambda item: (item[0][0], item[0][1])):
        ann = ax.annotate(label, p, xytext=(0, 0), textcoords="offset points", fontsize=fontsize, **text_kw)
        ann.set_in_layout(False)
        ann.update_positions(renderer)
        ext = Text.get_window_extent(ann, renderer)  # where the text sits about its anchor, px
        ex, ey, w, h = ext.x0 - x, ext.y0 - y, ext.width / to_px, ext.height / to_px
        best, best_cost = None, None
        for radius in _RADII:
            for dx, dy in _DIRECTIONS:
                ox = radius * dx + (-w if dx < 0 else (-w / 2 if dx == 0 else 0.0))
                oy = radius * 0.8 * dy
                x0, y0 = x + ex + ox * to_px, y + ey + oy * to_px
                box = _box(x0, y0, x0 + w * to_px, y0 + h * to_px)
                padded = _box(box.x0 - pad, box.y0 - pad, box.x1 + pad, box.y1 + pad)
                cost = sum(_area(padded, t) for t in taken) + 4 * _outside(box, frame)
                if best_cost is None or cost < best_cost - 1e-9:
                    best, best_cost = (ox, oy, box), cost
                if cost == 0:
                    break
            if best_cost == 0:
                break
        ox, oy, box = best
        ann.set_position((ox, oy))
        if ox * ox + oy * oy > 14.0**2:
            ann.remove()
            ann = ax.annotate(
                label,
                p,
                xytext=(ox, oy),
                textcoords="offset points",
                fontsize=fontsize,
                arrowprops={"arrowstyle": "-", "lw": 0.5, "color": "0.5", "shrinkA": 0, "shrinkB": 2},
                **text_kw,
            )
            ann.set_in_layout(False)
        taken.append(box)
        out.append(ann)
    return out


def _box(x0, y0, x1, y1):
    return Bbox.from_extents(x0, y0, x1, y1)


def _area(a, b) -> float:
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return w * h if w > 0 and h > 0 else 0.0


def _outside(box, frame) -> float:
    """Area of ``box`` outside ``frame``."""
    return box.width * box.height - _area(box, frame)
