"""Paper figures: one function per figure, shared by the notebooks and ``make figures``.

Every figure is drawn with the paper style (:func:`usvlos.plotting.style`) and exported by
:func:`usvlos.plotting.export` as vector PDF and 300 dpi PNG, byte-reproducibly.

Command line: ``python -m usvlos.paper.figures --out figures [NAME ...]``.
"""

from __future__ import annotations

import argparse
import sys

import matplotlib
import numpy as np

import usvlos as ul
from usvlos import plotting
from usvlos.plotting import COLUMN, export, style

__all__ = ["turning_circle", "vector_field_offset", "FIGURES", "figure_functions", "export_all",
           "main"]


def turning_circle():
    """The Otter's turning circle at (n1, n2) = (100, 60) rad/s and its mirror image."""
    import matplotlib.pyplot as plt
    otter = ul.vessels.Otter()
    with style():
        fig, ax = plt.subplots(figsize=(COLUMN, 3.0))
        for n, c in (((100.0, 60.0), "C0"), ((60.0, 100.0), "C1")):
            m = ul.maneuvers.turning_circle(otter, n=n, duration=120.0)
            plotting.plot_trajectory(m.df, ax=ax, color=c,
                                     label=f"n = {n[0]:.0f}, {n[1]:.0f} rad/s: R = "
                                           f"{m.turning_radius:.2f} m ({m.direction})")
        ax.legend(loc="lower center")
        ax.set_title("Otter turning circles (MSS: R = 6.85 m at 1.86 m/s)")
    return fig


def vector_field_offset():
    """The VFALOS inward offset delta(r) = r - r_v for several k (r_min = 1 m)."""
    import matplotlib.pyplot as plt
    r = np.geomspace(0.5, 100.0, 400)
    with style():
        fig, ax = plt.subplots(figsize=(COLUMN, 2.4))
        for k in (0.1, 0.3, 1.0, 3.0):
            ax.semilogx(r, ul.guidance.vf_offset(1.0 / r, k, 1.0), label=f"k = {k:g}")
        pts = np.array([1.5, 3, 5, 10, 20, 50])
        ax.semilogx(pts, [0.73, 0.53, 0.37, 0.21, 0.105, 0.04], "k.", label="sheet, k = 0.3")
        ax.set_xlabel("path radius r [m]")
        ax.set_ylabel(r"$\delta = r - r_v$ [m]")
        ax.legend()
    return fig


def figure_functions():
    """Every paper figure: ``{name: function returning a Figure}`` (functions of the
    analysis modules are imported here, lazily, so that ``usvlos.figures`` stays light)."""
    from usvlos.paper import comparison, sweep_figures
    return {
        "turning_circle": turning_circle,
        "vector_field_offset": vector_field_offset,
        "law_comparison_tuning": comparison.tuning_figure,
        "law_comparison_paths": comparison.paths_figure,
        "law_comparison_cross_track": comparison.cross_track_figure,
        "lake_monte_carlo": comparison.monte_carlo_figure,
        "robustness_envelope": comparison.envelope_figure,
        "sweep_kr_maps": sweep_figures.kr_maps,
        "sweep_delta_gamma_maps": sweep_figures.delta_gamma_maps,
        "sweep_4d_lines": sweep_figures.sweep_4d_lines,
        "sweep_bias_collapse": sweep_figures.bias_collapse,
    }


#: the names of every figure that ``make figures`` writes
FIGURES = ("turning_circle", "vector_field_offset", "law_comparison_tuning",
           "law_comparison_paths", "law_comparison_cross_track", "lake_monte_carlo",
           "robustness_envelope", "sweep_kr_maps", "sweep_delta_gamma_maps", "sweep_4d_lines",
           "sweep_bias_collapse")


def export_all(out="figures", names=None):
    """Regenerate the named figures (default: all) into ``out``; returns the files written."""
    import matplotlib.pyplot as plt
    names = list(FIGURES) if not names else list(names)
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        raise ValueError(f"figures {unknown} are not known; choose from {list(FIGURES)}")
    functions = figure_functions()
    files = []
    for name in names:
        fig = functions[name]()
        files += export(fig, name, out)
        plt.close(fig)
    return files


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m usvlos.paper.figures", description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help=f"figures to make (default: all of {list(FIGURES)})")
    ap.add_argument("--out", default="figures", help="output folder (default: figures)")
    args = ap.parse_args(argv)
    matplotlib.use("Agg")
    try:
        files = export_all(args.out, args.names)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for f in files:
        print(f)
    return 0


if __name__ == "__main__":
    sys.exit(main())
