"""Figure helpers for the notebooks: paths, trajectories, vessels, time series, V(t).

Plan views are drawn the way charts are read in NED: east ``y`` to the right, north ``x``
up, equal scales. Every function takes a :class:`usvlos.Result` (or plain arrays), draws on
the given matplotlib ``Axes`` (a new one when ``ax`` is None) and returns that ``Axes``;
angles are shown in degrees (radians inside, degrees at the edges).
"""

from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np

__all__ = [
    "STYLE",
    "COLUMN",
    "DOUBLE",
    "LAW_COLORS",
    "LAW_STYLES",
    "LAW_LABELS",
    "DRAW_ORDER",
    "law_style",
    "law_label",
    "draw_order",
    "law_gains",
    "current_text",
    "style",
    "export",
    "small_texts",
    "ned_axes",
    "plot_path",
    "plot_trajectory",
    "plot_vessel",
    "plot_arrow",
    "plot_time_series",
    "plot_cross_track",
    "plot_heading",
    "plot_lyapunov",
]

#: the paper style file (one column 3.5 in wide, serif 8 pt, TrueType fonts)
STYLE = str(Path(__file__).with_name("paper.mplstyle"))
#: figure widths, in: one column and two columns
COLUMN, DOUBLE = 3.5, 7.16

#: each law's colour, the same in every figure, animation and command-line plot: the paper's
#: three laws in a qualitative palette, the baselines in blues, Nelson's field in pink,
#: ArduPilot's L1 in brown
LAW_COLORS = {"los": "#a6cee3", "ilos": "#6baed6", "alos": "#2171b5",
              "tlos": "#1b9e77", "vfilos": "#d95f02", "vfalos": "#7570b3",
              "nelson": "#e7298a", "l1": "#a6761d"}
#: each law's line style (``Axes.plot`` keywords): the baselines dotted and dashed, VFILOS
#: dashed and drawn on top of a wider solid VFALOS (the two often coincide, and both show)
LAW_STYLES = {
    "los": dict(color=LAW_COLORS["los"], ls=":", lw=1.2),
    "ilos": dict(color=LAW_COLORS["ilos"], ls="-.", lw=0.9),
    "alos": dict(color=LAW_COLORS["alos"], ls=(0, (5, 1.5)), lw=0.9),
    "tlos": dict(color=LAW_COLORS["tlos"], ls="-", lw=0.9),
    "vfalos": dict(color=LAW_COLORS["vfalos"], ls="-", lw=1.6),
    "vfilos": dict(color=LAW_COLORS["vfilos"], ls=(0, (3, 2)), lw=0.9),
    "nelson": dict(color=LAW_COLORS["nelson"], ls=(0, (1, 1, 3, 1)), lw=0.9),
    "l1": dict(color=LAW_COLORS["l1"], ls=(0, (4, 1, 1, 1)), lw=0.9),
}
#: the laws' names as figures print them
LAW_LABELS = {"los": "LOS", "ilos": "ILOS", "alos": "ALOS", "tlos": "TLOS", "vfilos": "VFILOS",
              "vfalos": "VFALOS", "nelson": "Nelson", "l1": "L1"}
#: the order in which lines are drawn (VFILOS after VFALOS: dashed over solid)
DRAW_ORDER = ("los", "ilos", "alos", "tlos", "nelson", "l1", "vfalos", "vfilos")
#: styles of laws not in the palette (a user's), by their position among the unknown ones
_OTHER_STYLES = tuple(dict(color="k", ls=ls, lw=1.0) for ls in ("-", "--", ":", "-."))


def law_style(name, other=0):
    """The ``Axes.plot`` keywords of the law ``name`` (any case): its colour, line style and
    width from :data:`LAW_STYLES`, a fresh dict. A law not in the palette (a user's) is drawn
    in black with the ``other``-th of four line styles.

    Examples
    --------
    >>> law_style("VFALOS")
    {'color': '#7570b3', 'ls': '-', 'lw': 1.6}
    >>> law_style("mylaw", other=1)
    {'color': 'k', 'ls': '--', 'lw': 1.0}
    """
    key = str(name).lower()
    if key in LAW_STYLES:
        return dict(LAW_STYLES[key])
    return dict(_OTHER_STYLES[int(other) % len(_OTHER_STYLES)])


def law_label(name):
    """The printed name of the law ``name`` (any case): ``"vfalos"`` -> ``"VFALOS"``; a law not
    in :data:`LAW_LABELS` keeps its own name.

    Examples
    --------
    >>> law_label("nelson"), law_label("CurvatureLOS")
    ('Nelson', 'CurvatureLOS')
    """
    return LAW_LABELS.get(str(name).lower(), str(name))


def draw_order(names):
    """``names`` in :data:`DRAW_ORDER` (any case), the others after them in their order.

    Examples
    --------
    >>> draw_order(["VFILOS", "mine", "VFALOS", "TLOS"])
    ['TLOS', 'VFALOS', 'VFILOS', 'mine']
    """
    names = list(names)
    rank = {n: i for i, n in enumerate(DRAW_ORDER)}
    known = sorted((n for n in names if str(n).lower() in rank), key=lambda n: rank[str(n).lower()])
    return known + [n for n in names if str(n).lower() not in rank]


@contextlib.contextmanager
def style():
    """Context in which figures take the paper style (:data:`STYLE`)."""
    import matplotlib.pyplot as plt
    with plt.style.context(STYLE):
        yield


def _unit(doc):
    """The unit at the end of a parameter's doc (``"lookahead distance, m"`` -> ``"m"``)."""
    _, sep, tail = str(doc).rpartition(", ")
    tail = tail.strip()
    if not sep or not tail:
        return ""
    return tail if " " not in tail or tail.startswith("1/(") else ""


def law_gains(law, digits=3):
    """The parameters of a law (one run) as a short text with units: numbers to ``digits``
    significant digits, angles in degrees, flags as true / false.

    Examples
    --------
    >>> import usvlos as ul
    >>> law_gains(ul.guidance.VFALOS())
    'delta=5 m, gamma=0.002 1/(m s), k=0.3 1/m, r_min=1 m, beta_max=20 deg'
    >>> law_gains(ul.guidance.TLOS(delta_min=0.709097))
    'delta_min=0.709 m, delta_max=4 m, k_delta=1 1/m^2, arc_min=true, kappa_arc=0 1/m'
    """
    import dataclasses
    parts = []
    for f in dataclasses.fields(law):
        v = getattr(law, f.name)
        if np.ndim(v):
            v = np.asarray(v).ravel()
            if v.size != 1:
                raise ValueError(f"law={law.name}: {f.name} holds {v.size} values; law_gains "
                                 "describes one run")
            v = v[0]
        if isinstance(v, (bool, np.bool_)):
            parts.append(f"{f.name}={'true' if v else 'false'}")
        elif f.metadata.get("unit") == "rad":
            parts.append(f"{f.name}={np.rad2deg(float(v)):.{digits}g} deg")
        else:
            unit = _unit(f.metadata.get("doc", ""))
            parts.append(f"{f.name}={float(v):.{digits}g}" + (f" {unit}" if unit else ""))
    return ", ".join(parts)


def current_text(current):
    """The current of a scenario in words (its speed and where it flows towards, NED).

    Examples
    --------
    >>> import usvlos as ul
    >>> current_text(ul.Current(0.2, np.deg2rad(60.0)))
    'current 0.20 m/s towards 60 deg'
    >>> current_text(ul.Current(0.15, np.deg2rad(45.0), speed_std=0.05, direction_std=0.35))
    'current 0.15 m/s towards 45 deg (Gauss-Markov: std 0.05 m/s, 20 deg)'
    >>> current_text(None)
    'no current'
    """
    if current is None:
        return "no current"
    if getattr(current, "_table", None) is not None:
        return "current from a table of its time history"
    speed, direction = np.ravel(current.speed), np.ravel(current.direction)
    if speed.size != 1 or direction.size != 1:
        return "current varied over the runs"
    if float(speed[0]) == 0.0 and not current.speed_std:
        return "no current"
    text = f"current {float(speed[0]):.2f} m/s towards {np.rad2deg(float(direction[0])) % 360:.0f} deg"
    if current.speed_std or current.direction_std:
        text += (f" (Gauss-Markov: std {current.speed_std:.2f} m/s, "
                 f"{np.rad2deg(current.direction_std):.0f} deg)")
    return text


def export(fig, name, out="figures", formats=("pdf", "png")):
    """Write ``fig`` as ``out/name.pdf`` and ``out/name.png`` (300 dpi), byte-reproducibly.

    The metadata that carries dates and versions is stripped, so that exporting twice gives
    identical bytes. Returns the list of files written.

    Examples
    --------
    >>> import tempfile
    >>> import matplotlib.pyplot as plt
    >>> d = tempfile.mkdtemp()
    >>> with style():
    ...     fig, ax = plt.subplots()
    ...     _ = ax.plot([0, 1], [0, 1])
    >>> a = [open(f, "rb").read() for f in export(fig, "x", d)]
    >>> b = [open(f, "rb").read() for f in export(fig, "x", d)]
    >>> a == b
    True
    >>> plt.close(fig)
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    meta = {"pdf": {"CreationDate": None, "ModDate": None, "Producer": None, "Creator": None},
            "png": {"Software": None},
            "svg": {"Date": None, "Creator": None}}
    files = []
    for fmt in formats:
        if fmt not in meta:
            raise ValueError(f"formats: {fmt!r} is not one of {sorted(meta)}")
        f = out / f"{name}.{fmt}"
        with style():                 # font embedding and hash salt are read at save time
            fig.savefig(f, format=fmt, dpi=300, metadata=meta[fmt])
        files.append(str(f))
    return files


def small_texts(fig, min_size=7.0):
    """The visible, non-empty texts of ``fig`` set smaller than ``min_size`` points, as
    ``[(text, size), ...]``: at the figure's own size (e.g. :data:`COLUMN` or :data:`DOUBLE`
    wide, printed at 100 %) these would print below ``min_size``.

    Titles, labels, tick labels, legends, annotations and colour-bar texts are all found.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> with style():
    ...     fig, ax = plt.subplots(figsize=(COLUMN, 2.0))
    ...     _ = ax.set_title("fine")
    ...     _ = ax.text(0.5, 0.5, "tiny", fontsize=5)
    >>> small_texts(fig)
    [('tiny', 5.0)]
    >>> plt.close(fig)
    """
    from matplotlib.text import Text
    fig.canvas.draw()                       # tick labels exist once the figure is drawn
    out = []
    for t in fig.findobj(Text):
        if t.get_visible() and t.get_text().strip() and t.get_fontsize() < min_size - 1e-9:
            out.append((t.get_text(), float(t.get_fontsize())))
    return out


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt
        _, ax = plt.subplots()
    return ax


def _is_result(data):
    return hasattr(data, "run") and hasattr(data, "columns") and hasattr(data, "log")


def _frame(data, run):
    """A mapping of columns for one run: a Result's run, a DataFrame or a dict."""
    if _is_result(data):
        return data.run(run)
    return data


def ned_axes(ax=None, equal=True):
    """Label a plan view in NED: east ``y`` to the right, north ``x`` up, equal scales.

    Parameters
    ----------
    ax : matplotlib.axes.Axes, optional
    equal : bool
        Equal scales on both axes.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> ax = ned_axes()
    >>> ax.get_xlabel(), ax.get_ylabel()
    ('east y [m]', 'north x [m]')
    """
    ax = _axes(ax)
    ax.set_xlabel("east y [m]")
    ax.set_ylabel("north x [m]")
    if equal:
        ax.set_aspect("equal", adjustable="datalim")
    return ax


def plot_path(path, ax=None, ds=0.25, **kwargs):
    """Draw a path of :mod:`usvlos.paths` in plan view (east right, north up).

    Parameters
    ----------
    path : Line, Circle, Waypoints or SampledCurve
    ax : matplotlib.axes.Axes, optional
    ds : float
        Sampling step along the path, m.
    **kwargs
        Passed to ``Axes.plot`` (default: dashed grey, label "path").

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import usvlos as ul
    >>> ax = plot_path(ul.paths.Line((0, 0), (10, 5)), ds=5.0)   # 10 m north, 5 m east
    >>> print(np.round(ax.lines[0].get_xdata(), 3), np.round(ax.lines[0].get_ydata(), 3))
    [0.    2.236 4.472 5.   ] [ 0.     4.472  8.944 10.   ]
    """
    ax = _axes(ax)
    pts = path.sample(ds)
    x, y = pts["x"].to_numpy(), pts["y"].to_numpy()
    if path.closed:
        x, y = np.append(x, x[0]), np.append(y, y[0])
    style = dict(color="0.55", linestyle="--", linewidth=1.0, label="path")
    style.update(kwargs)
    ax.plot(y, x, **style)
    return ned_axes(ax)


def plot_trajectory(data, run=0, ax=None, path=None, **kwargs):
    """Draw a trajectory in plan view (east ``y`` right, north ``x`` up).

    Parameters
    ----------
    data : Result, DataFrame or (x, y)
        A simulation result (run ``run`` is drawn), a table with columns ``x`` and ``y``, or
        a pair of arrays of north and east positions.
    run : int
        Run of a batch result.
    ax : matplotlib.axes.Axes, optional
    path : path or bool, optional
        Also draw this path. For a Result, None or True draws its own path; False draws
        none. For tables and arrays, None draws none.
    **kwargs
        Passed to ``Axes.plot``.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> ax = plot_trajectory((np.array([0.0, 1.0, 2.0]), np.array([0.0, 0.5, 0.5])))
    >>> ax.lines[0].get_xdata().tolist()    # east on the horizontal axis
    [0.0, 0.5, 0.5]
    """
    ax = _axes(ax)
    if _is_result(data):
        d = data.run(run)
        x, y = d["x"].to_numpy(), d["y"].to_numpy()
        if path is None or path is True:
            path = data.scenario.path
    else:
        if path is True:
            raise ValueError("path=True draws a Result's own path; give the path itself")
        if isinstance(data, tuple):
            x, y = (np.asarray(a, dtype=float) for a in data)
        else:
            x, y = np.asarray(data["x"], dtype=float), np.asarray(data["y"], dtype=float)
    if path is not None and path is not False:
        plot_path(path, ax=ax)
    ax.plot(y, x, **kwargs)
    return ned_axes(ax)


def plot_vessel(x, y, psi, ax=None, length=2.0, beam=1.0, **kwargs):
    """Draw a boat outline at north ``x``, east ``y`` with heading ``psi`` (rad).

    The outline is a pointed hull of the given length and beam; the bow lies at
    ``(x + L/2 cos psi, y + L/2 sin psi)``.

    Parameters
    ----------
    x, y : float
        Position, m (north, east).
    psi : float
        Heading, rad.
    ax : matplotlib.axes.Axes, optional
    length, beam : float
        Size of the outline, m.
    **kwargs
        Passed to ``matplotlib.patches.Polygon``.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> ax = plot_vessel(0.0, 0.0, np.pi / 2, length=2.0)   # heading east
    >>> bow = ax.patches[0].get_xy()[0]
    >>> print(np.round(bow, 6))                              # (east, north)
    [1. 0.]
    """
    ax = _axes(ax)
    from matplotlib.patches import Polygon

    # body axes: forward, starboard; bow first
    body = np.array([[0.5, 0.0], [0.2, 0.5], [-0.5, 0.5], [-0.5, -0.5], [0.2, -0.5]])
    body = body * np.array([length, beam])
    c, s = np.cos(psi), np.sin(psi)
    north = x + c * body[:, 0] - s * body[:, 1]
    east = y + s * body[:, 0] + c * body[:, 1]
    style = dict(facecolor="tab:orange", edgecolor="k", linewidth=0.8, zorder=5)
    style.update(kwargs)
    ax.add_patch(Polygon(np.column_stack([east, north]), closed=True, **style))
    ax.update_datalim(np.column_stack([east, north]))
    ax.autoscale_view()
    return ax


def plot_arrow(x, y, heading, length=1.0, ax=None, **kwargs):
    """Draw an arrow from north ``x``, east ``y`` along the NED ``heading`` (rad).

    Parameters
    ----------
    x, y : float
        Start, m (north, east).
    heading : float
        Direction from north towards east, rad.
    length : float
        Arrow length, m.
    ax : matplotlib.axes.Axes, optional
    **kwargs
        Passed to ``arrowprops`` of ``Axes.annotate`` (e.g. ``color``).

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> ax = plot_arrow(0.0, 0.0, np.pi / 2, length=2.0)     # towards the east
    >>> print(np.round(ax.texts[0].xy, 6))                   # the tip, (east, north)
    [2. 0.]
    """
    ax = _axes(ax)
    tip = (y + length * np.sin(heading), x + length * np.cos(heading))
    props = dict(arrowstyle="->", lw=1.5, color="k")
    props.update(kwargs)
    ax.annotate("", xy=tip, xytext=(y, x), arrowprops=props)
    ax.update_datalim([(y, x), tip])
    ax.autoscale_view()
    return ax


def plot_time_series(data, column, runs=None, ax=None, scale=1.0, labels=None, **kwargs):
    """Plot one logged quantity against time, for some runs of a result.

    Parameters
    ----------
    data : Result or (t, y)
        A simulation result, or arrays ``t`` and ``y`` of shape (T,) or (N, T).
    column : str
        The logged quantity (ignored for arrays, except as the y label).
    runs : sequence of int, optional
        Runs to draw (default: all).
    scale : float
        Multiply the values (e.g. ``180 / pi`` for degrees).
    labels : sequence of str, optional
        One legend label per drawn run.
    **kwargs
        Passed to ``Axes.plot``.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> ax = plot_time_series((np.arange(3.0), np.array([[1.0, 2.0, np.nan]])), "y_e")
    >>> ax.lines[0].get_ydata().tolist()
    [1.0, 2.0]
    """
    ax = _axes(ax)
    if _is_result(data):
        t, y = data["t"], data[column]
    else:
        t, y = (np.atleast_2d(np.asarray(a, dtype=float)) for a in data)
        t, y = np.broadcast_arrays(t, y)
    runs = range(y.shape[0]) if runs is None else runs
    for j, i in enumerate(runs):
        ok = np.isfinite(t[i]) & np.isfinite(y[i])
        kw = dict(kwargs)
        if labels is not None:
            kw["label"] = labels[j]
        ax.plot(t[i, ok], scale * y[i, ok], **kw)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(column)
    return ax


def plot_cross_track(data, runs=None, ax=None, labels=None, column="y_e", **kwargs):
    """Cross-track error (``y_e > 0`` to starboard) against time, with the zero line.

    Parameters
    ----------
    data : Result or (t, y)
        As in :func:`plot_time_series`.
    runs, labels
        Runs to draw and their legend labels.
    ax : matplotlib.axes.Axes, optional
    column : str
        The logged error to draw (``"e_v"`` for the vector-field error).
    **kwargs
        Passed to ``Axes.plot``.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> ax = plot_cross_track((np.arange(3.0), np.array([2.0, 0.5, -0.1])))
    >>> ax.get_ylabel()
    'y_e [m] (> 0 starboard)'
    """
    ax = plot_time_series(data, column, runs=runs, ax=ax, labels=labels, **kwargs)
    ax.axhline(0.0, color="0.6", linewidth=0.8, zorder=0)
    ax.set_ylabel(f"{column} [m] (> 0 starboard)" if column == "y_e" else f"{column} [m]")
    return ax


def plot_heading(data, run=0, ax=None, desired=True, **kwargs):
    """Heading ``psi`` (and the desired ``psi_d``) of one run in degrees, unwrapped.

    Parameters
    ----------
    data : Result, DataFrame or dict
        With ``t``, ``psi`` and (if ``desired``) ``psi_d``.
    run : int
        Run of a batch result.
    ax : matplotlib.axes.Axes, optional
    desired : bool
        Also draw ``psi_d`` (dashed).
    **kwargs
        Passed to ``Axes.plot`` for ``psi``.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> d = {"t": np.arange(3.0), "psi": np.array([3.1, -3.1, -3.0]),
    ...      "psi_d": np.array([3.1, 3.1, 3.1])}
    >>> ax = plot_heading(d)
    >>> print(np.round(ax.lines[0].get_ydata(), 1))     # no jump at +-180 deg
    [177.6 182.4 188.1]
    """
    ax = _axes(ax)
    d = _frame(data, run)
    t = np.asarray(d["t"], dtype=float)
    ax.plot(t, np.rad2deg(np.unwrap(np.asarray(d["psi"], dtype=float))), label="psi", **kwargs)
    if desired:
        ax.plot(t, np.rad2deg(np.unwrap(np.asarray(d["psi_d"], dtype=float))), "--",
                label="psi_d")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("heading [deg]")
    return ax


def plot_lyapunov(t, V, ax=None, envelope=None, shade_increase=True, tol=0.0, logy=True,
                  **kwargs):
    """V(t) on a log scale, the intervals where it increases shaded, and an envelope.

    Parameters
    ----------
    t, V : ndarray, shape (T,)
        One run (NaN samples are skipped).
    ax : matplotlib.axes.Axes, optional
    envelope : callable, optional
        An envelope ``t -> A exp(-rate (t - t0))`` (e.g. :func:`usvlos.lyapunov.fit_envelope`)
        drawn dashed.
    shade_increase : bool
        Shade the time intervals where ``V(t_k+1) - V(t_k) > tol``.
    tol : float
        Threshold of the increases that are shaded, m^2.
    logy : bool
        Logarithmic V axis.
    **kwargs
        Passed to ``Axes.plot`` for V.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> ax = plot_lyapunov(np.arange(5.0), np.array([4.0, 3.0, 3.5, 1.0, 1.2]))
    >>> ax.lines[0].get_ydata().tolist()
    [4.0, 3.0, 3.5, 1.0, 1.2]
    >>> len(ax.collections)                  # the shading of the two increases
    1
    """
    ax = _axes(ax)
    t = np.asarray(t, dtype=float)
    V = np.asarray(V, dtype=float)
    ok = np.isfinite(t) & np.isfinite(V)
    t, V = t[ok], V[ok]
    style = dict(label="V")
    style.update(kwargs)
    ax.plot(t, V, **style)
    if envelope is not None:
        ax.plot(t, envelope(t), "k--", linewidth=1.0, label="envelope")
    if shade_increase and t.size > 1:
        up = np.diff(V) > tol
        if up.any():
            # shade [t_k, t_k+1] for each increasing step: mark both ends of the step
            mask = np.zeros(t.size, dtype=bool)
            mask[:-1] |= up
            mask[1:] |= up
            ax.fill_between(t, 0, 1, where=mask, transform=ax.get_xaxis_transform(),
                            color="tab:red", alpha=0.2, linewidth=0, label="V increases")
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("V [m^2]")
    return ax
