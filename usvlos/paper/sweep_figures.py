"""Figures of parameter sweeps: heat maps over two parameters, metrics against one parameter.

The functions take a sweep table -- one row per run, the swept parameters and the metric
columns of :data:`usvlos.metrics.METRICS`, as returned by :func:`usvlos.sweep.sweep` or
:meth:`usvlos.simulate.Result.metrics` -- and return a matplotlib Figure drawn with the paper
style (:func:`usvlos.plotting.style`). Small helpers reshape a table into a grid
(:func:`grid_of`), give the cell edges of a grid (:func:`cell_edges`) and the cells a
vector-field law refuses on a path (:func:`vf_refused`: ``r_v = r - delta(1/r) <= 0`` on its
tightest arc), so that a map can show the refused region instead of failing.

The sweeps of notebook ``03_parameter_sweeps`` are here as experiments that return tables
(:func:`kr_tables`, :func:`delta_gamma_tables`, :func:`sweep_4d_table`,
:func:`heading_lag_deg`; :func:`grid_table` runs a grid as one batch and keeps the refused
cells as NaN) and figures that only draw them (:func:`kr_maps`, :func:`delta_gamma_maps`,
:func:`sweep_4d_lines`, :func:`bias_collapse`); :mod:`usvlos.paper.figures` computes each
table once and hands it to the figures.

Conventions: a heat map's image array is ``Z[i, j]`` = the value at ``y = ys[i]``,
``x = xs[j]``; cells without a value are NaN (masked, drawn blank), refused cells are NaN and
hatched.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib import patheffects as _patheffects

from usvlos import plotting as _figures
from usvlos.guidance.kernels import vf_offset

__all__ = ["METRIC_LABELS", "PARAM_LABELS", "vf_refused", "grid_of", "cell_edges",
           "heatmap", "heatmaps", "metric_lines", "metric_scatter", "grid_table",
           "theory_curves", "kr_tables", "kr_maps", "delta_gamma_tables", "delta_gamma_maps",
           "load_sweep_4d", "sweep_4d_table", "sweep_4d_lines", "bias_collapse", "heading_lag_deg",
           "PAPER_PATHS", "T_START", "KR_K", "KR_R_MIN_SPAN", "DG_DELTA", "DG_GAMMA",
           "GRID_4D", "STORE_4D"]

#: axis labels of the metric columns
METRIC_LABELS = {
    "iae": r"IAE [m s]", "ise": r"ISE [m$^2$ s]", "itae": r"ITAE [m s$^2$]",
    "mean_abs_ye": r"mean $|y_e|$ [m]", "rms_ye": r"RMS $y_e$ [m]",
    "max_abs_ye": r"max $|y_e|$ [m]", "overshoot": "overshoot [m]",
    "settling_time": "settling time [s]", "effort_tau_r": r"$\int|\tau_r|\,dt$ [N m s]",
    "tv_n": r"TV($n_{cmd}$) [rad/s]", "time_to_complete": "time to complete [s]",
}
#: axis labels of the usual swept parameters (and of derived columns)
PARAM_LABELS = {
    "k": r"$k$ [1/m]", "r_min": r"$r_{min}$ [m]", "delta": r"$\Delta$ [m]",
    "gamma": r"$\gamma$ [1/(m s)]", "sigma": r"$\sigma$", "d_arc": r"$\delta(1/r)$ [m]",
    "bias_deg": r"$\arctan(\delta/\Delta)$ [deg]",
}
_AGG = ("mean", "median", "min", "max")


def _figure_legend(fig, ax, ncol=6):
    """The legend of ``ax`` for the whole figure, above the panels (off the data)."""
    h, lab = ax.get_legend_handles_labels()
    if h:
        fig.legend(h, lab, loc="outside upper center", ncol=min(len(h), ncol))


def _label(name, labels=None):
    labels = labels or {}
    return labels.get(name, METRIC_LABELS.get(name, PARAM_LABELS.get(name, name)))


def vf_refused(path, k, r_min):
    """Where a vector-field law (VFALOS, VFILOS) refuses ``(k, r_min)`` on ``path``.

    The law needs ``r_v = r - delta(1/r) > 0`` on the tightest arc (radius
    ``r = 1 / path.max_curvature``), with ``delta(kappa) = (2/pi) r_min atan(kappa / k)``;
    the test is the one of the law's ``check_path``, element by element (the arguments
    broadcast). A path without arcs refuses nothing.

    Examples
    --------
    >>> import usvlos as ul
    >>> path = ul.paths.Waypoints([(0, 0), (60, 0), (60, 20), (0, 20)], turn_radius=10.0)
    >>> vf_refused(path, k=[0.05, 0.05, 3.0], r_min=[10.0, 20.0, 20.0]).tolist()
    [False, True, False]
    """
    k, r_min = np.broadcast_arrays(np.asarray(k, dtype=float), np.asarray(r_min, dtype=float))
    kmax = float(path.max_curvature)
    if kmax == 0.0:
        return np.zeros(k.shape, dtype=bool)
    return (1.0 / kmax - vf_offset(kmax, k, r_min)) <= 0.0


def grid_of(table, x, y, value, agg="mean", xs=None, ys=None):
    """Reshape a sweep table into a grid: ``xs, ys, Z`` with ``Z[i, j]`` at ``(ys[i], xs[j])``.

    Rows sharing ``(x, y)`` (other parameters, seeds) are combined with ``agg`` (``mean``,
    ``median``, ``min``, ``max``; NaN values are skipped, all-NaN gives NaN). Cells without a
    row are NaN.

    Parameters
    ----------
    table : DataFrame
    x, y : str
        Columns on the horizontal and vertical axis.
    value : str
        Column to grid.
    agg : str
    xs, ys : array, optional
        The grid values (default: the sorted distinct values of the table).

    Examples
    --------
    >>> t = pd.DataFrame(dict(a=[1, 2, 1, 2], b=[10, 10, 20, 20], m=[1., 2., 3., np.nan]))
    >>> xs, ys, Z = grid_of(t, "a", "b", "m")
    >>> Z.tolist()
    [[1.0, 2.0], [3.0, nan]]
    """
    if agg not in _AGG:
        raise ValueError(f"agg={agg!r} must be one of {list(_AGG)}")
    missing = [c for c in (x, y, value) if c not in table.columns]
    if missing:
        raise ValueError(f"columns {missing} are not in the table; it has {list(table.columns)}")
    xs = np.unique(table[x].to_numpy(dtype=float)) if xs is None else np.asarray(xs, float)
    ys = np.unique(table[y].to_numpy(dtype=float)) if ys is None else np.asarray(ys, float)
    cells = table.groupby([y, x])[value].agg(agg)
    Z = cells.unstack(x).reindex(index=ys, columns=xs).to_numpy(dtype=float)
    return xs, ys, Z


def cell_edges(values, log=False):
    """Edges of the cells centred on sorted grid ``values`` (geometric midpoints if ``log``).

    Examples
    --------
    >>> cell_edges([1.0, 2.0, 4.0]).tolist()
    [0.5, 1.5, 3.0, 5.0]
    >>> np.round(cell_edges([1.0, 10.0, 100.0], log=True), 3).tolist()
    [0.316, 3.162, 31.623, 316.228]
    """
    v = np.asarray(values, dtype=float)
    if v.ndim != 1 or v.size == 0:
        raise ValueError(f"values={values!r} must be a non-empty 1-D sequence")
    if v.size > 1 and np.any(np.diff(v) <= 0):
        raise ValueError("values must be strictly increasing")
    if log:
        if np.any(v <= 0):
            raise ValueError("log cell edges need positive values")
        return np.exp(cell_edges(np.log(v)))
    if v.size == 1:
        h = 0.5 * abs(v[0]) if v[0] != 0 else 0.5
        return np.array([v[0] - h, v[0] + h])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def _auto_log(values):
    """Positive values spanning more than a decade that are closer to geometric than to
    arithmetic spacing read best on a log axis."""
    v = np.asarray(values, dtype=float)
    if v.size < 3 or np.any(v <= 0) or v[-1] / v[0] < 10.0:
        return False
    d_lin, d_log = np.diff(v), np.diff(np.log(v))
    return bool(np.std(d_log) / np.mean(d_log) < np.std(d_lin) / np.mean(d_lin))


def _plain_log_ticks(axis, lo, hi):
    """Log axis ticks written as plain numbers (0.01, 0.1, 1, ...); 1-2-5 steps when the axis
    spans less than two decades."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter
    narrow = np.log10(hi / lo) < 2.0
    axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0) if narrow else (1.0,)))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())


def _refused_grid(table, x, y, xs, ys, refused):
    if refused is None:
        return None
    if isinstance(refused, str):
        if refused not in table.columns:
            return None
        _, _, R = grid_of(table.assign(**{refused: table[refused].astype(float)}), x, y,
                          refused, agg="max", xs=xs, ys=ys)
        return np.nan_to_num(R, nan=0.0) > 0
    R = np.asarray(refused, dtype=bool)
    if R.shape != (len(ys), len(xs)):
        raise ValueError(f"refused has shape {R.shape}; expected (len(ys), len(xs)) = "
                         f"{(len(ys), len(xs))}")
    return R


def _masked_grid(table, x, y, value, agg, refused):
    """grid_of with the refused cells set to NaN; also returns the refused mask (or None)."""
    xs, ys, Z = grid_of(table, x, y, value, agg=agg)
    R = _refused_grid(table, x, y, xs, ys, refused)
    if R is not None:
        Z = np.where(R, np.nan, Z)
    return xs, ys, Z, R


def heatmap(table, x, y, value, *, ax=None, agg="mean", refused="refused", logx=None,
            logy=None, lognorm=False, vmin=None, vmax=None, cmap="viridis", best="min",
            best_per_x=False, curves=(), contours=None, colorbar=True, title=None,
            labels=None, legend=True):
    """Heat map of ``value`` over two parameters of a sweep table.

    Parameters
    ----------
    table : DataFrame
        One row per run; see :func:`grid_of` for how rows sharing a cell are combined.
    x, y, value : str
        Horizontal, vertical parameter and the coloured column.
    ax : Axes, optional
        Draw into it (its figure is returned); default: a new one-column figure.
    agg : str
        ``mean``, ``median``, ``min`` or ``max`` over the rows of a cell.
    refused : str, bool array or None
        Column of the table (True: the law refused the cell) or a ``(len(ys), len(xs))``
        mask. Refused cells are NaN in the image and hatched. A missing column is ignored.
    logx, logy : bool, optional
        Logarithmic axes (default: when the grid values are geometrically spaced).
    lognorm : bool
        Logarithmic colour scale.
    vmin, vmax : float, optional
    cmap : str
    best : {"min", "max", None}
        Mark the best cell with a star and its value.
    best_per_x : bool
        Also mark the best cell of each column (e.g. the best gamma of each Delta).
    curves : sequence of dict
        Lines to overlay: ``dict(x=..., y=..., label=..., **plot_kwargs)``.
    contours : dict, optional
        ``dict(func=f, levels=[...], fmt="%g", colors="w")``: contour lines of
        ``f(X, Y)`` evaluated on a fine grid of the axes (e.g. the vector-field offset).
    colorbar, legend : bool
    title : str, optional
    labels : dict, optional
        Axis labels overriding :data:`PARAM_LABELS` / :data:`METRIC_LABELS`.

    Returns
    -------
    Figure
        Its first image (``ax.collections[0]``, a QuadMesh) holds ``Z`` of :func:`grid_of`
        with refused cells set to NaN; the axes carry ``ax.heatmap = dict(xs=, ys=, Z=,
        refused=)``.

    Examples
    --------
    >>> t = pd.DataFrame(dict(a=[1., 2., 1., 2.], b=[1., 1., 2., 2.], m=[4., 3., 2., 1.],
    ...                       refused=[False, False, False, True]))
    >>> fig = heatmap(t, "a", "b", "m")
    >>> fig.axes[0].collections[0].get_array().filled(np.nan).tolist()
    [[4.0, 3.0], [2.0, nan]]
    """
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm, Normalize
    from matplotlib.patches import Rectangle

    if best not in ("min", "max", None):
        raise ValueError(f"best={best!r} must be 'min', 'max' or None")
    xs, ys, Z, R = _masked_grid(table, x, y, value, agg, refused)
    logx = _auto_log(xs) if logx is None else bool(logx)
    logy = _auto_log(ys) if logy is None else bool(logy)
    xe, ye = cell_edges(xs, logx), cell_edges(ys, logy)
    finite = Z[np.isfinite(Z)]
    with _figures.style():
        if ax is None:
            fig, ax = plt.subplots(figsize=(_figures.COLUMN, 2.6))
        fig = ax.figure
        lo = vmin if vmin is not None else (finite.min() if finite.size else 1.0)
        hi = vmax if vmax is not None else (finite.max() if finite.size else 1.0)
        if lognorm:
            lo = max(lo, np.finfo(float).tiny)
            norm = LogNorm(vmin=lo, vmax=max(hi, lo * (1 + 1e-9)))
        else:
            norm = Normalize(vmin=lo, vmax=hi)
        mesh = ax.pcolormesh(xe, ye, np.ma.masked_invalid(Z), cmap=cmap, norm=norm,
                             shading="flat", rasterized=True)
        ax.grid(False)
        if logx:
            ax.set_xscale("log")
            _plain_log_ticks(ax.xaxis, xe[0], xe[-1])
        if logy:
            ax.set_yscale("log")
            _plain_log_ticks(ax.yaxis, ye[0], ye[-1])
        ax.set_xlim(xe[0], xe[-1])
        ax.set_ylim(ye[0], ye[-1])
        if R is not None and R.any():
            first = True
            for i, j in zip(*np.nonzero(R)):
                ax.add_patch(Rectangle((xe[j], ye[i]), xe[j + 1] - xe[j], ye[i + 1] - ye[i],
                                       facecolor="0.85", edgecolor="0.45", hatch="////",
                                       linewidth=0.0, label="refused ($r_v \\leq 0$)"
                                       if first else None))
                first = False
        if contours is not None:
            fx = np.geomspace(xe[0], xe[-1], 200) if logx else np.linspace(xe[0], xe[-1], 200)
            fy = np.geomspace(ye[0], ye[-1], 200) if logy else np.linspace(ye[0], ye[-1], 200)
            FX, FY = np.meshgrid(fx, fy)
            cs = ax.contour(FX, FY, contours["func"](FX, FY), levels=contours["levels"],
                            colors=contours.get("colors", "w"), linewidths=0.6,
                            linestyles=contours.get("linestyles", "--"))
            ax.clabel(cs, fmt=contours.get("fmt", "%g"), fontsize=7)
        for c in curves:
            c = dict(c)
            cx, cy = c.pop("x"), c.pop("y")
            c.setdefault("color", "w")
            c.setdefault("linewidth", 1.0)
            ax.plot(cx, cy, **c)
        if best_per_x and best is not None and finite.size:
            pick = np.nanargmin if best == "min" else np.nanargmax
            cols = [j for j in range(len(xs)) if np.isfinite(Z[:, j]).any()]
            rows = [pick(Z[:, j]) for j in cols]
            ax.plot(xs[cols], ys[rows], "o", mfc="none", mec="r", ms=4, mew=0.8,
                    label="best per column")
        if best is not None and finite.size:
            i, j = np.unravel_index((np.nanargmin if best == "min" else np.nanargmax)(Z),
                                    Z.shape)
            ax.plot(xs[j], ys[i], marker="*", color="r", mec="k", mew=0.4, ms=8,
                    linestyle="none", label=f"best ({best})")
            ax.annotate(f"{Z[i, j]:.3g}", (xs[j], ys[i]), xytext=(4, 3),
                        textcoords="offset points", fontsize=7, color="r",
                        path_effects=[_patheffects.withStroke(linewidth=1.5, foreground="w")])
        ax.set_xlabel(_label(x, labels))
        ax.set_ylabel(_label(y, labels))
        if title is not None:
            ax.set_title(title)
        if colorbar:
            cb = fig.colorbar(mesh, ax=ax, label=_label(value, labels))
            if lognorm:
                from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter
                cb.ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
                cb.ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
                cb.ax.yaxis.set_minor_formatter(NullFormatter())
        if legend and ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=3)   # off the map
    ax.heatmap = dict(xs=xs, ys=ys, Z=Z, refused=R)
    return fig


def heatmaps(tables, x, y, values=("rms_ye",), *, panel_kw=None, value_kw=None, lognorm=None,
             shared=True, width=None, height=2.2, **kwargs):
    """Heat maps of several tables (columns) and values (rows), one colour scale per row.

    Parameters
    ----------
    tables : dict
        ``{name: table}``; the names become the column titles.
    x, y : str
    values : sequence of str
        One row of panels per value.
    panel_kw : dict, optional
        ``{name: dict(...)}``: extra :func:`heatmap` arguments for one table's panels
        (e.g. its ``curves`` or ``contours``).
    value_kw : dict, optional
        ``{value: dict(...)}``: extra :func:`heatmap` arguments for one row (e.g.
        ``best=None`` for an effort).
    lognorm : bool or collection of str
        Logarithmic colour scale for every row (bool) or for the values named.
    shared : bool or collection of str
        One colour scale per row (min and max over the row's panels), for every row (bool)
        or for the values named; otherwise each panel has its own scale and colour bar.
    width, height : float
        Figure width (default: two columns) and height per row, in.
    **kwargs
        Passed to every :func:`heatmap`.

    Examples
    --------
    >>> t = pd.DataFrame(dict(a=[1., 2., 1., 2.], b=[1., 1., 2., 2.], m=[4., 3., 2., 1.]))
    >>> fig = heatmaps({"A": t, "B": t.assign(m=2 * t.m)}, "a", "b", ["m"])
    >>> [ax.get_title() for ax in fig.axes[:2]]
    ['A', 'B']
    """
    import matplotlib.pyplot as plt
    width = _figures.DOUBLE if width is None else width
    values = [values] if isinstance(values, str) else list(values)
    names = list(tables)
    panel_kw = panel_kw or {}
    value_kw = value_kw or {}

    def _pick(option, value):
        if isinstance(option, (set, frozenset, list, tuple)):
            return value in option
        return bool(option)

    with _figures.style():
        fig, axes = plt.subplots(len(values), len(names), figsize=(width, height * len(values)),
                                 squeeze=False)
        for r, value in enumerate(values):
            one_scale = _pick(shared, value)
            lims = {}
            if one_scale:
                vals = [_masked_grid(tables[n], x, y, value, kwargs.get("agg", "mean"),
                                     kwargs.get("refused", "refused"))[2] for n in names]
                allv = np.concatenate([v[np.isfinite(v)] for v in vals])
                if allv.size:
                    lims = dict(vmin=float(allv.min()), vmax=float(allv.max()))
            for c, n in enumerate(names):
                kw = dict(kwargs)
                kw.update(lims)
                kw.update(value_kw.get(value, {}))
                kw.update(panel_kw.get(n, {}))
                kw.pop("legend", None)
                heatmap(tables[n], x, y, value, ax=axes[r, c], lognorm=_pick(lognorm, value),
                        colorbar=(c == len(names) - 1) or not one_scale,
                        title=n if r == 0 else None, legend=False, **kw)
        seen = {}
        for ax in axes.ravel():                       # one legend for the figure, below it
            for h, lab in zip(*ax.get_legend_handles_labels()):
                seen.setdefault(lab, h)
        if seen:
            fig.legend(list(seen.values()), list(seen), loc="outside lower center",
                       ncol=min(len(seen), 5))
    return fig


def metric_lines(table, x, metrics=("rms_ye", "max_abs_ye", "overshoot", "settling_time",
                                    "effort_tau_r", "tv_n"), *, hue=None, band=(0.1, 0.9),
                 show_best=True, logx=None, logy=(), marks=None, width=None,
                 height=1.25, ncols=None, labels=None):
    """Metrics (rows) against one or more parameters (columns), bands over the others.

    For each value of a parameter ``x`` the rows of the table with that value (every
    combination of the other parameters and seeds) give the median (line), the ``band``
    quantiles (shaded) and the minimum (dotted: the best the other parameters can do).
    With ``hue``, one median line per value of ``hue`` instead (and no band unless several
    rows share an ``(x, hue)`` pair). NaN values (e.g. runs that never settled) are skipped.

    Parameters
    ----------
    table : DataFrame
    x : str or sequence of str
        One column of panels per parameter.
    metrics : sequence of str
        One row of panels per metric.
    hue : str, optional
    band : (float, float) or None
    show_best : bool
    logx : bool, optional
        Log x axes (default: for geometrically spaced values).
    logy : collection of str
        Metrics drawn on a log y axis.
    marks : dict, optional
        ``{x name: [(value, label), ...]}``: vertical reference lines.
    width, height : float
        Figure width (default: two columns), and height per row of panels, in.
    ncols : int, optional
        With a single parameter ``x``: wrap the metric panels into this many columns.
    labels : dict, optional

    Returns
    -------
    Figure
        Axes ``[row, col]`` = ``(metric, parameter)`` (with ``ncols``: the metrics in reading
        order); the median lines are the first lines of each axes (``ax.lines[0]``, without
        hue).

    Examples
    --------
    >>> t = pd.DataFrame(dict(p=[1., 1., 2., 2.], q=[0., 1., 0., 1.], m=[1., 3., 2., 6.]))
    >>> fig = metric_lines(t, "p", ["m"])
    >>> fig.axes[0].lines[0].get_ydata().tolist()        # median over q
    [2.0, 4.0]
    """
    import matplotlib.pyplot as plt
    width = _figures.DOUBLE if width is None else width
    xs_names = [x] if isinstance(x, str) else list(x)
    metrics = [metrics] if isinstance(metrics, str) else list(metrics)
    marks = marks or {}
    wrap = ncols is not None and len(xs_names) == 1
    with _figures.style():
        if wrap:
            nrows = -(-len(metrics) // ncols)
            fig, grid = plt.subplots(nrows, ncols, figsize=(width, height * nrows + 0.3),
                                     squeeze=False, sharex=True)
            for extra in grid.ravel()[len(metrics):]:
                extra.set_visible(False)
            axes = grid.ravel()[:len(metrics)].reshape(-1, 1)
        else:
            fig, axes = plt.subplots(len(metrics), len(xs_names),
                                     figsize=(width, height * len(metrics) + 0.3),
                                     squeeze=False, sharex="col", sharey="row")
        for c, xn in enumerate(xs_names):
            xv = np.unique(table[xn].to_numpy(dtype=float))
            lx = _auto_log(xv) if logx is None else bool(logx)
            for r, m in enumerate(metrics):
                ax = axes[r, c]
                if hue is None:
                    g = table.groupby(xn)[m]
                    med = g.median().reindex(xv)
                    ax.plot(xv, med.to_numpy(), color="C0", label="median")
                    if band is not None:
                        lo = g.quantile(band[0]).reindex(xv).to_numpy()
                        hi = g.quantile(band[1]).reindex(xv).to_numpy()
                        ax.fill_between(xv, lo, hi, color="C0", alpha=0.25, linewidth=0,
                                        label=f"{100 * band[0]:.0f}-{100 * band[1]:.0f} %")
                    if show_best:
                        ax.plot(xv, g.min().reindex(xv).to_numpy(), ":", color="k",
                                label="best")
                else:
                    for h, (hv, sub) in enumerate(table.groupby(hue)):
                        g = sub.groupby(xn)[m]
                        xh = np.unique(sub[xn].to_numpy(dtype=float))
                        ax.plot(xh, g.median().reindex(xh).to_numpy(), color=f"C{h % 10}",
                                label=f"{_label(hue, labels).split(' [')[0]} = {hv:.3g}")
                        if band is not None and g.size().max() > 1:
                            ax.fill_between(xh, g.quantile(band[0]).reindex(xh).to_numpy(),
                                            g.quantile(band[1]).reindex(xh).to_numpy(),
                                            color=f"C{h % 10}", alpha=0.15, linewidth=0)
                for v, text in marks.get(xn, ()):
                    ax.axvline(v, color="0.3", linestyle="--", linewidth=0.7)
                    if r == 0:
                        ax.annotate(text, (v, 1.0), xycoords=("data", "axes fraction"),
                                    xytext=(2, -2), textcoords="offset points", fontsize=7,
                                    va="top")
                if lx:
                    ax.set_xscale("log")
                    _plain_log_ticks(ax.xaxis, xv[0], xv[-1])
                if m in logy:
                    ax.set_yscale("log")
                    yv = table[m].to_numpy(dtype=float)
                    yv = yv[np.isfinite(yv) & (yv > 0)]
                    if yv.size:
                        _plain_log_ticks(ax.yaxis, yv.min(), yv.max())
                if c == 0:
                    ax.set_ylabel(_label(m, labels))
                if wrap or r == len(metrics) - 1:
                    ax.set_xlabel(_label(xn, labels))
        if hue is not None or band is not None or show_best:
            _figure_legend(fig, axes[0, 0])
    return fig


def metric_scatter(tables, x, metrics=("rms_ye", "max_abs_ye"), *, width=None,
                   height=2.0, logy=(), labels=None, marker="o", size=6):
    """Scatter of metrics (panels) against a column ``x``, one colour per table.

    Used to show a collapse: e.g. every ``(k, r_min)`` cell against the offset
    ``delta(1/r)`` they produce on the arc.

    Examples
    --------
    >>> t = pd.DataFrame(dict(d=[0., 1., 2.], m=[2., 1., 2.]))
    >>> fig = metric_scatter({"A": t}, "d", ["m"])
    >>> fig.axes[0].collections[0].get_offsets().tolist()
    [[0.0, 2.0], [1.0, 1.0], [2.0, 2.0]]
    """
    import matplotlib.pyplot as plt
    width = _figures.DOUBLE if width is None else width
    metrics = [metrics] if isinstance(metrics, str) else list(metrics)
    with _figures.style():
        fig, axes = plt.subplots(1, len(metrics), figsize=(width, height), squeeze=False)
        for ax, m in zip(axes[0], metrics):
            for i, (name, t) in enumerate(tables.items()):
                ax.scatter(t[x], t[m], s=size, marker=marker, color=f"C{i % 10}",
                           label=name, linewidths=0)
            if m in logy:
                ax.set_yscale("log")
            ax.set_xlabel(_label(x, labels))
            ax.set_ylabel(_label(m, labels))
        _figure_legend(fig, axes[0, 0])
    return fig


# ----------------------------------------------------------------------------------------
# The sweeps of notebook 03: experiments that return tables, figures that draw them

#: the paper-style paths of ``usvlos/data/scenarios`` that the sweeps run on
PAPER_PATHS = ("uturn", "lawnmower", "curve")
#: start of the window of RMS, max |y_e| and effort (after the approach from the 5 m offset), s
T_START = 30.0
#: the (k, r_min) maps: k values, and r_min from 0 to this many times the tightest radius
KR_K = np.geomspace(0.03, 10.0, 10)
KR_R_MIN_SPAN = 1.8
#: the (Delta, gamma) maps
DG_DELTA = np.geomspace(1.5, 20.0, 10)
DG_GAMMA = np.geomspace(1e-4, 0.3, 10)
#: the 4-D grid (k, r_min, Delta, gamma) of VFALOS on the uturn: 6^4 = 1296 runs, every
#: (k, r_min) accepted on the uturn's 10 m arc
GRID_4D = dict(k=(0.03, 0.075, 0.19, 0.48, 1.2, 3.0), r_min=(0.0, 2.0, 4.0, 6.0, 8.0, 10.0),
               delta=(1.5, 2.5, 4.0, 6.0, 9.0, 14.0), gamma=(3e-4, 1e-3, 3e-3, 0.01, 0.03, 0.1))
#: where notebook 03 stores the 4-D sweep when ``USVLOS_WRITE_RESULTS=1`` (relative to the
#: repository root)
STORE_4D = Path("data") / "sweeps" / "vfalos_4d_uturn.csv"


def grid_table(scenario, grid, law="vfalos", *, t_start=T_START, eps=0.5, **fixed):
    """Every combination of a grid of law parameters on ``scenario``, simulated as ONE batch.

    Unlike :func:`usvlos.sweep.sweep`, which refuses a grid with one combination that the law
    rejects, combinations a vector-field law refuses on the path (:func:`vf_refused`) are
    kept: they are not simulated, their metrics are NaN and their ``refused`` column is True.

    Parameters
    ----------
    scenario : Scenario
    grid : dict
        Law parameter -> 1-D values; the full product is run (first parameter slowest).
    law : str
        A name of :data:`usvlos.guidance.LAWS`.
    t_start, eps : metric options of :meth:`usvlos.simulate.Result.metrics`.
    **fixed
        Law parameters held constant (the others take the law's defaults).

    Returns
    -------
    DataFrame
        The grid parameters, ``refused`` and the metric columns, one row per combination;
        ``attrs`` holds the path's largest curvature (``kappa``), the speed and the
        autopilot's heading gain (``k_psi``).

    Examples
    --------
    >>> import usvlos as ul
    >>> sc = ul.Scenario(vessel=ul.vessels.Otter(), duration=10.0, initial=dict(y=1.0, s=0.0),
    ...                  path=ul.paths.Waypoints([(0, 0), (60, 0), (60, 20)], turn_radius=10.0))
    >>> t = grid_table(sc, dict(k=[0.05, 1.0], r_min=[1.0, 30.0]), t_start=2.0)
    >>> t[["k", "r_min", "refused"]].to_numpy().tolist()
    [[0.05, 1.0, False], [0.05, 30.0, True], [1.0, 1.0, False], [1.0, 30.0, False]]
    >>> bool(t["iae"].isna().tolist() == [False, True, False, False])
    True
    """
    import dataclasses

    from usvlos.control import default_controller
    from usvlos.guidance.laws import LAWS
    from usvlos.metrics import METRICS
    from usvlos.simulate import METRIC_COLUMNS, simulate
    from usvlos.vessels import Vessel3DOF

    try:
        cls = LAWS[str(law).lower()]
    except KeyError:
        raise ValueError(f"law={law!r} is not known; choose one of {sorted(LAWS)}") from None
    names = list(grid)
    mesh = np.meshgrid(*[np.asarray(v, dtype=float) for v in grid.values()], indexing="ij")
    table = pd.DataFrame({n: m.ravel() for n, m in zip(names, mesh)})
    params = {f.name: f.default for f in dataclasses.fields(cls)}
    params.update(fixed)
    params.update({n: table[n].to_numpy() for n in names})
    if "k" in params and "r_min" in params:
        refused = vf_refused(scenario.path, params["k"], params["r_min"])
    else:
        refused = np.zeros(len(table), dtype=bool)
    table["refused"] = np.broadcast_to(refused, (len(table),)).copy()
    ok = ~table["refused"].to_numpy()
    metrics = None
    if ok.any():
        run = cls(**{n: (v[ok] if np.ndim(v) else v) for n, v in params.items()})
        metrics = simulate(scenario, run, columns=METRIC_COLUMNS).metrics(
            t_start=t_start, eps=eps, parameters=False)
    for c in METRICS:
        col = np.full(len(table), np.nan)
        if metrics is not None:
            col[ok] = metrics[c].to_numpy()
        table[c] = col
    vessel = scenario.vessel
    table.attrs.update(kappa=float(scenario.path.max_curvature),
                       speed=float(scenario.speed) if np.ndim(scenario.speed) == 0
                       and not hasattr(scenario.speed, "mode") else float("nan"),
                       k_psi=float((scenario.controller or default_controller(vessel)).k_psi)
                       if isinstance(vessel, Vessel3DOF) else float("nan"))
    return table


def _paper_scenarios(names):
    from usvlos.scenario_files import load_scenario
    return {n: load_scenario(n)[0] for n in names}


def kr_tables(names=PAPER_PATHS):
    """The (k, r_min) grids of VFALOS on the named scenarios (``d_arc`` = delta on the
    tightest arc added); the other parameters as in :class:`usvlos.guidance.VFALOS`."""
    out = {}
    for name, sc in _paper_scenarios(names).items():
        kappa = float(sc.path.max_curvature)
        t = grid_table(sc, dict(k=KR_K, r_min=np.linspace(0.0, KR_R_MIN_SPAN / kappa, 10)))
        t["d_arc"] = vf_offset(kappa, t["k"], t["r_min"])
        out[name] = t
    return out


def kr_maps(tables, values=("rms_ye", "tv_n")):
    """Heat maps over (k, r_min) on the paper paths, refused cells hatched, with contours of
    the offset delta on the tightest arc (from ``table.attrs["kappa"]``).

    Parameters
    ----------
    tables : dict
        ``{path name: table}`` as from :func:`kr_tables`.
    values : sequence of str
        Rows of maps (the first shares one colour scale, the others not).
    """
    panel_kw = {}
    for name, t in tables.items():
        kappa = t.attrs.get("kappa")
        if kappa:
            panel_kw[name] = dict(contours=dict(
                func=(lambda K, R, kap=kappa: vf_offset(kap, K, R)),
                levels=[0.5, 1.0, 2.0, 4.0], fmt="%g m"))
    values = list(values)
    return heatmaps(tables, "k", "r_min", values, lognorm=True, shared={values[0]},
                    value_kw={v: dict(best=None) for v in values[1:]}, panel_kw=panel_kw,
                    height=2.3)


def theory_curves(deltas, speed, k_psi):
    """The two ALOS gains of notebook 03 as overlay curves: critical damping of
    ``s^2 + (U/Delta) s + U gamma`` (``gamma_c = U / (4 Delta^2)``) and the Hurwitz limit with
    a first-order heading loop (``gamma_max = k_psi / Delta``).

    Examples
    --------
    >>> c = theory_curves([5.0], 1.5, 0.5)
    >>> [round(float(x["y"][0]), 3) for x in c]
    [0.015, 0.1]
    """
    d = np.asarray(deltas, dtype=float)
    return [dict(x=d, y=speed / (4.0 * d ** 2), label=r"$\gamma_c = U/(4\Delta^2)$", color="C1"),
            dict(x=d, y=k_psi / d, label=r"$\gamma_{max} = k_\psi/\Delta$", color="r",
                 linestyle="--")]


def delta_gamma_tables(names=PAPER_PATHS):
    """The (Delta, gamma) grids of VFALOS on the named scenarios (k, r_min: the defaults)."""
    return {name: grid_table(sc, dict(delta=DG_DELTA, gamma=DG_GAMMA))
            for name, sc in _paper_scenarios(names).items()}


def delta_gamma_maps(tables, values=("rms_ye", "tv_n"), speed=None, k_psi=None):
    """Heat maps over (Delta, gamma) on the paper paths with the best gamma of each Delta and
    the curves of :func:`theory_curves` (speed and heading gain from the tables' ``attrs``
    unless given)."""
    first = next(iter(tables.values()))
    speed = first.attrs.get("speed", 1.5) if speed is None else speed
    k_psi = first.attrs.get("k_psi", 0.5) if k_psi is None else k_psi
    deltas = np.unique(np.concatenate([t["delta"].to_numpy(float) for t in tables.values()]))
    values = list(values)
    value_kw = {v: dict(best=None) for v in values[1:]}
    value_kw[values[0]] = dict(best_per_x=True)
    return heatmaps(tables, "delta", "gamma", values, lognorm=True, shared={values[0]},
                    value_kw=value_kw, curves=theory_curves(deltas, speed, k_psi), height=2.3)


def sweep_4d_table(scenario=None, grid=None, seed=0, store=None, kappa=None):
    """The 4-D sweep of VFALOS (:data:`GRID_4D`) on the uturn as ONE :func:`usvlos.sweep.sweep`
    call, with the offset on the arc ``d_arc`` and the heading bias
    ``bias_deg = atan(d_arc / Delta)`` added.

    Parameters
    ----------
    scenario : Scenario, optional
        Default: ``load_scenario("uturn")``.
    grid : dict, optional
        Default: :data:`GRID_4D`.
    seed : int
    store : path, optional
        A sweep store to write (and resume from); default: none.
    kappa : float, optional
        Curvature of ``d_arc``; default: the path's largest.
    """
    from usvlos.sweep import sweep
    if scenario is None:
        from usvlos.scenario_files import load_scenario
        scenario, _ = load_scenario("uturn")
    grid = {k: list(v) for k, v in (GRID_4D if grid is None else grid).items()}
    t = sweep(scenario, "vfalos", grid=grid, seeds=[seed], store=store, t_start=T_START,
              progress=False)
    return _with_bias(t, float(scenario.path.max_curvature) if kappa is None else kappa)


def load_sweep_4d(path, kappa=0.1):
    """A stored 4-D sweep as a DataFrame, with the offset on the arc ``d_arc`` (curvature
    ``kappa``, 1/m: the uturn's) and the heading bias ``bias_deg = atan(d_arc / Delta)``."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"the 4-D sweep store {str(path)!r} does not exist; run notebook "
                         "03_parameter_sweeps.ipynb to write it")
    t = pd.read_csv(path)
    return _with_bias(t, kappa)


def _with_bias(t, kappa=0.1):
    t = t.copy()
    t["d_arc"] = vf_offset(kappa, t["k"], t["r_min"])
    t["bias_deg"] = np.rad2deg(np.arctan(t["d_arc"] / t["delta"]))
    return t


def sweep_4d_lines(table, metrics=("rms_ye", "max_abs_ye", "overshoot", "settling_time",
                                   "effort_tau_r", "tv_n")):
    """Metrics of the 4-D sweep against each of k, r_min, Delta, gamma (median, 10-90 % band
    and best over the other three). ``table``: the sweep's table (:func:`sweep_4d_table`)."""
    return metric_lines(table, ["k", "r_min", "delta", "gamma"], list(metrics),
                        logy={"effort_tau_r", "tv_n"}, height=1.1)


def bias_collapse(table, lag_deg=None, metrics=("rms_ye", "max_abs_ye")):
    """Every run of the 4-D sweep against its heading bias on the arc, ``atan(delta/Delta)``,
    one colour per Delta, with a reference line at ``lag_deg`` (e.g. the
    :func:`heading_lag_deg` of the Otter on the uturn's 10 m arc at 1.5 m/s; None: no line)."""
    if "bias_deg" not in table.columns:
        table = _with_bias(table)
    fig = metric_scatter({f"$\\Delta$ = {d:g} m": t for d, t in table.groupby("delta")},
                         "bias_deg", list(metrics), size=4)
    with _figures.style():
        for ax in fig.axes:
            if lag_deg is not None:
                ax.axvline(lag_deg, color="k", linestyle="--", linewidth=0.8)
            ax.set_ylim(0.0, min(3.5, float(np.nanmax(table[list(metrics)].to_numpy())) * 1.05))
    return fig


def heading_lag_deg(vessel, radius, speed, duration=200.0, t_settle=150.0):
    """Steady heading lag minus crab angle, ``psi_d - psi - beta`` in degrees, of plain LOS
    (VFALOS with gamma = 0, r_min = 0, Delta = 5 m) on a clockwise circle in calm water: the
    heading bias an arc of that radius asks of the guidance law.

    Examples
    --------
    >>> import usvlos as ul
    >>> print(f"{heading_lag_deg(ul.vessels.Otter(), 10.0, 1.5):.1f} deg")
    18.0 deg
    """
    from usvlos.guidance.laws import VFALOS
    from usvlos.paths import Circle, ssa
    from usvlos.simulate import simulate
    circle = Circle(center=(0.0, 0.0), radius=radius, clockwise=True)
    d = simulate(vessel, circle, VFALOS(gamma=0.0, r_min=0.0), duration=duration, speed=speed,
                 initial=dict(x=radius, y=0.0, psi=np.pi / 2, u=speed)).run(0)
    tail = d[d["t"] >= t_settle]
    return float(np.rad2deg(np.mean(ssa(tail["psi_d"] - tail["psi"])
                                    - np.arctan2(tail["v"], tail["u"]))))
