"""Figures of the regime maps: they draw the tables of :mod:`usvlos.paper.regimes`.

Each function takes computed data and returns a matplotlib Figure in the paper style
(:func:`usvlos.plotting.style`); none runs an experiment. The ratios VFALOS / peer are drawn
with a diverging colormap centred at 1 (blue: VFALOS better, red: worse).
"""

from __future__ import annotations

import math

import numpy as np

from usvlos.paper import regimes as _rg
from usvlos.plotting import COLUMN, DOUBLE, style

__all__ = ["CMAP", "ratio_maps", "direction_figure", "strong_current_figure"]

#: the diverging colormap of the ratio maps (blue below 1: VFALOS better)
CMAP = "RdBu_r"
_LABEL = {"tlos": "TLOS", "vfilos": "VFILOS", "vfalos": "VFALOS"}
_AXIS = {"radius": "circle radius R [m]", "current_speed": "current speed [m/s]",
         "speed": "desired speed U [m/s]"}


def _plt():
    import matplotlib.pyplot as plt
    return plt


def _norm(Z):
    from matplotlib.colors import TwoSlopeNorm
    finite = Z[np.isfinite(Z)]
    lo = min(float(finite.min()) if finite.size else 0.9, 0.99)
    hi = max(float(finite.max()) if finite.size else 1.1, 1.01)
    return TwoSlopeNorm(vcenter=1.0, vmin=lo, vmax=hi)


def ratio_maps(family, index="radius", columns="current_speed", peers=_rg.PEERS,
               title=None):
    """Heat maps of the median ratio RMS y_e VFALOS / peer per cell of ``index`` x
    ``columns`` (:func:`usvlos.paper.regimes.ratio_table`), one panel per peer, each cell
    labelled with its value.

    Examples
    --------
    >>> import pandas as pd
    >>> fam = pd.DataFrame({"radius": [5.0, 5.0, 10.0, 10.0], "current_speed": [0.0, 0.2] * 2,
    ...                     "rms_vfalos": [1.0, 1.0, 1.0, 1.0], "rms_vfilos": [2.0, 1.0, 1.0, 0.5],
    ...                     "rms_tlos": [1.0] * 4})
    >>> fig = ratio_maps(fam)
    >>> fig.axes[0].collections[0].get_array().tolist()
    [[0.5, 1.0], [1.0, 2.0]]
    """
    plt = _plt()
    with style():
        fig, axes = plt.subplots(1, len(peers), figsize=(DOUBLE, 2.6), layout="constrained",
                                 squeeze=False)
        for ax, peer in zip(axes[0], peers):
            tab = _rg.ratio_table(family, index, columns, peer=peer)
            Z = tab.to_numpy(dtype=float)
            ny, nx = Z.shape
            norm = _norm(Z)
            mesh = ax.pcolormesh(np.arange(nx + 1), np.arange(ny + 1), np.ma.masked_invalid(Z),
                                 cmap=CMAP, norm=norm, shading="flat", rasterized=True)
            for i in range(ny):
                for j in range(nx):
                    if np.isfinite(Z[i, j]):
                        dark = abs(float(norm(Z[i, j])) - 0.5) > 0.3
                        ax.text(j + 0.5, i + 0.5, f"{Z[i, j]:.2f}", ha="center", va="center",
                                fontsize=7, color="w" if dark else "k")
            ax.set_xticks(np.arange(nx) + 0.5, [f"{v:g}" for v in tab.columns])
            ax.set_yticks(np.arange(ny) + 0.5, [f"{v:g}" for v in tab.index])
            ax.set_xlabel(_AXIS.get(columns, columns))
            ax.set_ylabel(_AXIS.get(index, index))
            ax.grid(False)
            ax.set_title(f"VFALOS / {_LABEL.get(peer, peer)}, median RMS $y_e$ ratio")
            fig.colorbar(mesh, ax=ax, shrink=0.9)
        if title:
            fig.suptitle(title)
    return fig


def direction_figure(family, peers=_rg.PEERS):
    """Polar plots of the ratio VFALOS / peer against the current direction (NED: 0 deg
    along the path, clockwise), one line per current speed, the circle ``ratio = 1`` dashed.

    Examples
    --------
    >>> import pandas as pd
    >>> fam = pd.DataFrame({"direction_deg": [0.0, 90.0, 180.0, 270.0], "current_speed": 0.2,
    ...                     "rms_vfalos": [1.0, 1.0, 1.0, 1.0], "rms_vfilos": [1.0, 2.0, 1.0, 0.5],
    ...                     "rms_tlos": 1.0})
    >>> fig = direction_figure(fam)
    >>> np.round(fig.axes[0].lines[0].get_ydata(), 2).tolist()
    [1.0, 0.5, 1.0, 2.0, 1.0]
    """
    plt = _plt()
    speeds = sorted(family["current_speed"].unique())
    styles = ("-", "--", "-.", ":")
    with style():
        fig, axes = plt.subplots(1, len(peers), figsize=(DOUBLE, 3.2), layout="constrained",
                                 subplot_kw=dict(projection="polar"), squeeze=False)
        for ax, peer in zip(axes[0], peers):
            tab = _rg.ratio_table(family, "direction_deg", "current_speed", peer=peer)
            vals = tab.to_numpy(float)
            lo, hi = min(np.nanmin(vals), 1.0), max(np.nanmax(vals), 1.0)
            pad = 0.1 * (hi - lo) + 1e-3
            for k, v in enumerate(speeds):
                th = np.deg2rad(np.append(tab.index.to_numpy(float), tab.index[0] + 360.0))
                r = np.append(tab[v].to_numpy(float), tab[v].iloc[0])
                ax.plot(th, r, ls=styles[k % len(styles)], color=f"C{k}",
                        label=f"{v:g} m/s")
            ring = np.linspace(0.0, 2 * math.pi, 181)
            ax.plot(ring, np.ones_like(ring), color="k", lw=0.6, ls=(0, (2, 2)))
            ax.set_theta_zero_location("N")
            ax.set_theta_direction(-1)
            ax.set_rlabel_position(135.0)
            ax.set_ylim(max(0.0, lo - pad), hi + pad)
            ax.set_title(f"VFALOS / {_LABEL.get(peer, peer)} vs current direction")
        handles, labels = axes[0][0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncol=len(speeds),
                   title="current speed (start 5 m to starboard; 0 deg: along the path)")
    return fig


def strong_current_figure(strong, onsets=None):
    """The tail offset against the cross-current: VFILOS, VFALOS at each ``beta_max`` and the
    offset ``Delta tan(crab - beta_max)`` of a saturated estimate (dotted); ``onsets``
    ``{beta_max_deg: m/s}`` draws where the crab reaches the bound.

    Examples
    --------
    >>> import pandas as pd
    >>> st = pd.DataFrame({"law": ["vfilos", "vfalos@20"] * 2, "beta_max_deg": [np.nan, 20.0] * 2,
    ...                    "cross_speed": [0.0, 0.0, 1.0, 1.0], "offset": [0.0, 0.0, 0.05, 0.4],
    ...                    "predicted": [np.nan, 0.0, np.nan, 0.38]})
    >>> fig = strong_current_figure(st)
    >>> fig.axes[0].lines[1].get_ydata().tolist()
    [0.0, 0.4]
    """
    plt = _plt()
    colors = {"vfilos": "#d95f02"}
    with style():
        fig, ax = plt.subplots(figsize=(COLUMN, 2.6), layout="constrained")
        for k, (name, g) in enumerate(strong.groupby("law", sort=False)):
            g = g.sort_values("cross_speed")
            b = g["beta_max_deg"].iloc[0]
            label = "VFILOS" if name == "vfilos" else f"VFALOS, $\\beta_{{max}}$ = {b:g} deg"
            color = colors.get(name, f"C{k + 2}")
            ax.plot(g["cross_speed"], g["offset"], color=color, marker="o", ms=2.5, lw=1.0,
                    label=label)
            if np.isfinite(b) and (g["predicted"] > 0).any():
                ax.plot(g["cross_speed"], g["predicted"], color=color, ls=":", lw=1.2,
                        label=f"$\\Delta\\tan$(crab $-$ {b:g} deg)")
        for b, v in (onsets or {}).items():
            ax.axvline(v, color="0.5", lw=0.6, ls="--")
            ax.text(v, ax.get_ylim()[1], f" crab = {b:g} deg", rotation=90, va="top",
                    ha="right", fontsize=7, color="0.3")
        ax.set_xlabel("current across the path [m/s]")
        ax.set_ylabel("mean $y_e$ at the end [m]")
        ax.set_title("strong cross-currents, tuned gains")
        fig.legend(*ax.get_legend_handles_labels(), loc="outside upper center", ncol=2)
    return fig
