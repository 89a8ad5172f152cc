"""tools/plot_common.py — shared helpers and the figure standard of horizon's plot scripts.

Each plot_*.py script is called as `/usr/bin/python3 tools/plot_X.py DATA.json OUT.png`
by `horizon experiment ... --plot DIR`; the JSON is written by the CLI and
holds every number the plot shows, so tests can check the numbers directly.

The standard every figure follows is docs/figures.md. This module applies it:
`figure()` makes a figure with constrained layout at the saving resolution,
`style(i)` gives series i a colour of a colour-blind-safe palette together with
a marker and a line style (so series stay apart in greyscale), and `save()`
draws the figure, checks its layout with matplotlib's renderer and writes the
PNG. A figure whose layout fails the check is still written (to be looked at),
its problems are printed on stderr and the script exits with LAYOUT_EXIT.

The check (`layout_problems`): every visible text artist (titles, axis labels,
tick labels, annotations, legends) lies inside the figure, no two of them
overlap, and no legend or annotation covers plotted data (lines, markers, bars,
error bars, bands) of its axes.
"""
import json
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import Collection, PolyCollection  # noqa: E402
from matplotlib.legend import Legend  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402
from matplotlib.text import Text  # noqa: E402
from matplotlib.transforms import Bbox  # noqa: E402

DPI = 110
LAYOUT_EXIT = 4  # exit code of a script whose figure fails the layout check

# Okabe & Ito's palette (distinct for the common colour-vision deficiencies),
# ordered so that neighbours also differ in lightness; yellow last (faint on white).
PALETTE = ["#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7", "#56B4E9", "#000000", "#F0E442"]
MARKERS = ["o", "s", "^", "D", "v", "P", "X", "*"]
LINESTYLES = ["-", "--", "-.", ":", (0, (5, 1, 1, 1, 1, 1)), (0, (3, 1)), (0, (1, 2)), (0, (6, 2, 2, 2))]
HATCHES = ["", "//", "..", "xx", "\\\\", "++", "oo", "--"]
PAPER = {"color": "#555555", "linestyle": (0, (4, 2)), "linewidth": 1.2}  # the paper's numbers

plt.rcParams.update({
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.prop_cycle": matplotlib.cycler(color=PALETTE),
    "axes.grid": True,
    "grid.alpha": 0.3,
    "legend.framealpha": 0.9,
})


def load_args():
    if len(sys.argv) != 3:
        sys.stderr.write(f"usage: {sys.argv[0]} DATA.json OUT.png\n")
        sys.exit(2)
    with open(sys.argv[1], encoding="utf-8") as f:
        return json.load(f), sys.argv[2]


def colour(i):
    return PALETTE[i % len(PALETTE)]


def style(i):
    """Colour, marker and line style of series i (greyscale keeps the marker and the dash)."""
    return {"color": colour(i), "marker": MARKERS[i % len(MARKERS)], "linestyle": LINESTYLES[i % len(LINESTYLES)]}


def figure(width, height, **kw):
    """plt.subplots with constrained layout at the saving resolution."""
    return plt.subplots(figsize=(width, height), dpi=DPI, layout="constrained", **kw)


def legend_right(ax, handles=None, labels=None, **kw):
    """The legend right of the axes, outside the data; constrained layout makes room for it."""
    args = [] if handles is None else [handles, labels]
    return ax.legend(*args, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, **kw)


def ms(v):
    return f"{v:.1f}" if abs(v) < 100 else f"{v:.0f}"


# --- the layout check ------------------------------------------------------------


def _name(artist):
    if isinstance(artist, Legend):
        return "legend"
    if isinstance(artist, Text):
        return f"text {artist.get_text()!r}"
    return type(artist).__name__


def _texts(fig, renderer):
    """(artist, bbox) of every visible, non-empty text artist; a legend counts as one box."""
    out = []
    seen = set()

    def add(t):
        if t is None or id(t) in seen or not t.get_visible():
            return
        seen.add(id(t))
        if isinstance(t, Text) and not t.get_text().strip():
            return
        bb = t.get_window_extent(renderer)
        if bb.width > 0 and bb.height > 0:
            out.append((t, bb))

    for t in fig.texts:
        add(t)
    if fig._suptitle is not None:
        add(fig._suptitle)
    for lg in fig.legends:
        add(lg)
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        for t in (ax.title, ax._left_title, ax._right_title):
            add(t)
        for axis in (ax.xaxis, ax.yaxis) if ax.axison else ():
            add(axis.label)
            add(axis.get_offset_text())
            lo, hi = sorted(axis.get_view_interval())
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                loc = tick.get_loc()
                if loc is None or not (lo - 1e-9 * (abs(lo) + abs(hi)) <= loc <= hi + 1e-9 * (abs(lo) + abs(hi))):
                    continue
                for lab in (tick.label1, tick.label2):
                    if lab.get_visible():
                        add(lab)
        for t in ax.texts:
            add(t)
        if ax.get_legend() is not None:
            add(ax.get_legend())
    return out


def _data_paths(ax):
    """(kind, name, shape) of the plotted data of an axes in display space: line segments ("line"),
    marker and bar boxes ("box"), filled areas ("area")."""
    paths = []
    for ln in ax.lines:
        if not ln.get_visible():
            continue
        xy = ln.get_xydata()
        if len(xy) == 0:
            continue
        pts = ln.get_transform().transform(xy)
        pts = [p for p in pts if math.isfinite(p[0]) and math.isfinite(p[1])]
        if not pts:
            continue
        if ln.get_linestyle() not in ("None", "none", "", " ") and len(pts) > 1:
            paths.append(("line", _name_of(ln), matplotlib.path.Path(pts)))
        if ln.get_marker() not in (None, "None", "none", "", " "):
            r = ln.get_markersize() * ln.figure.dpi / 72.0 / 2.0
            for x, y in pts:
                paths.append(("box", _name_of(ln), Bbox([[x - r, y - r], [x + r, y + r]])))
    for p in ax.patches:
        if isinstance(p, Rectangle) and p.get_visible() and p.get_height() != 0 and p.get_width() != 0:
            paths.append(("box", _name_of(p), p.get_window_extent()))
    for c in ax.collections:
        if not isinstance(c, Collection) or not c.get_visible():
            continue
        offsets = c.get_offsets()
        if len(c.get_paths()) and len(offsets) > 1 and c.get_offset_transform() is not None and \
                len(c.get_paths()) == 1:  # a scatter: one marker path at many offsets
            pts = c.get_offset_transform().transform(offsets)
            r = 3.0
            for x, y in pts:
                if math.isfinite(x) and math.isfinite(y):
                    paths.append(("box", _name_of(c), Bbox([[x - r, y - r], [x + r, y + r]])))
            continue
        tr = c.get_transform()
        kind = "area" if isinstance(c, PolyCollection) else "line"  # a filled band covers its inside too
        for path in c.get_paths():
            dp = tr.transform_path(path)
            if len(dp.vertices):
                paths.append((kind, _name_of(c), dp))
    return paths


def _name_of(artist):
    lab = artist.get_label() if hasattr(artist, "get_label") else ""
    if lab and not lab.startswith("_"):
        return f"{type(artist).__name__} {lab!r}"
    return type(artist).__name__


def _overlap(a, b, tol=0.5):
    """True if the boxes overlap by more than `tol` pixels in both directions."""
    return (min(a.x1, b.x1) - max(a.x0, b.x0) > tol) and (min(a.y1, b.y1) - max(a.y0, b.y0) > tol)


def _covers(box, kind, obj):
    if kind == "box":
        return _overlap(box, obj, tol=0.0)
    return obj.intersects_bbox(box, filled=(kind == "area"))


def layout_problems(fig):
    """Everything wrong with the layout of a drawn figure, as readable lines (empty: passes)."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    problems = []
    fb = Bbox([[0, 0], [fig.bbox.width, fig.bbox.height]])
    texts = _texts(fig, renderer)
    for t, bb in texts:
        if bb.x0 < fb.x0 - 0.5 or bb.y0 < fb.y0 - 0.5 or bb.x1 > fb.x1 + 0.5 or bb.y1 > fb.y1 + 0.5:
            problems.append(f"{_name(t)} is clipped: {_fmt_box(bb)} outside the figure {_fmt_box(fb)}")
    for i in range(len(texts)):
        for j in range(i + 1, len(texts)):
            (a, ab), (b, bb) = texts[i], texts[j]
            if _overlap(ab, bb):
                problems.append(f"{_name(a)} overlaps {_name(b)}: {_fmt_box(ab)} and {_fmt_box(bb)}")
    # Legends and annotations must not cover the data of their axes (figure legends: of any axes).
    for t, bb in texts:
        if not (isinstance(t, Legend) or any(t in ax.texts for ax in fig.axes)):
            continue
        axes = [t.axes] if getattr(t, "axes", None) is not None and not (isinstance(t, Legend) and t.parent is fig) \
            else fig.axes
        for ax in axes:
            for kind, what, obj in _data_paths(ax):
                if _covers(bb, kind, obj):
                    problems.append(f"{_name(t)} covers plotted data ({what}) at {_fmt_box(bb)}")
                    break
    return problems


def _fmt_box(b):
    return f"[{b.x0:.0f},{b.y0:.0f} – {b.x1:.0f},{b.y1:.0f}] px"


def check(fig, what=""):
    """Prints the layout problems of `fig` on stderr; True if there are none."""
    problems = layout_problems(fig)
    for p in problems:
        sys.stderr.write(f"{what or sys.argv[0]}: layout check failed: {p}\n")
    return not problems


def save(fig, out):
    """Draws, checks the layout, writes the PNG; exits with LAYOUT_EXIT if the check failed."""
    fig.set_dpi(DPI)
    if fig.get_layout_engine() is None:  # a figure not made by figure(): lay it out before checking
        fig.tight_layout()
    ok = check(fig, f"{sys.argv[0]} ({out})")
    fig.savefig(out, dpi=DPI)
    plt.close(fig)
    if not ok:
        sys.exit(LAYOUT_EXIT)
