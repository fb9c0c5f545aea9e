"""Paper figures: the registry of ``make figures``, shared with the notebooks.

Each figure is a function that *draws* data; each experiment is a function that *computes*
it. :data:`EXPERIMENTS` names the experiments (with the experiments they build on) and
:data:`REGISTRY` names the figures (with the experiments they draw). :func:`export_all`
computes every experiment the requested figures need exactly once, hands it to every figure
that needs it, and exports each figure with :func:`usvlos.plotting.export` as vector PDF and
300 dpi PNG, byte-reproducibly. The notebooks call the same experiment and figure functions.

Command line: ``python -m usvlos.paper.figures --out figures [NAME ...]``.
"""

from __future__ import annotations

import argparse
import sys

import matplotlib
import numpy as np

from usvlos import plotting
from usvlos.guidance.kernels import vf_offset
from usvlos.maneuvers import turning_circle as _turning_circle
from usvlos.paper import adaptation as ada
from usvlos.paper import comparison as cmp
from usvlos.paper import regime_figures as rgf
from usvlos.paper import regimes as rg
from usvlos.paper import sweep_figures as sf
from usvlos.plotting import COLUMN, export, style
from usvlos.vessels import Otter

__all__ = ["turning_circles", "turning_circle", "vector_field_offset", "frames_and_signs",
           "EXPERIMENTS",
           "REGISTRY", "FIGURES", "compute", "export_all", "main"]


# ----------------------------------------------------------------------------------------
# The figures of this module: an experiment and a drawing each, and two drawings

def turning_circles(n_pairs=((100.0, 60.0), (60.0, 100.0)), duration=120.0):
    """The Otter's turning circles at the propeller speed pairs ``n_pairs`` (rad/s):
    ``[(n, TurningCircle), ...]`` of :func:`usvlos.maneuvers.turning_circle`."""
    otter = Otter()
    return [(n, _turning_circle(otter, n=n, duration=duration)) for n in n_pairs]


def turning_circle(circles):
    """The turning circles of :func:`turning_circles` in plan view, one colour each."""
    import matplotlib.pyplot as plt
    with style():
        fig, ax = plt.subplots(figsize=(COLUMN, 3.0), layout="constrained")
        for (n, m), c, ls in zip(circles, ("C0", "C1", "C2", "C3"), ("-", "--", ":", "-.")):
            plotting.plot_trajectory(m.df, ax=ax, color=c, ls=ls,
                                     label=f"n = {n[0]:.0f}, {n[1]:.0f} rad/s: R = "
                                           f"{m.turning_radius:.2f} m ({m.direction})")
        fig.legend(*ax.get_legend_handles_labels(), loc="outside upper center", ncol=1)
        ax.set_title("Otter turning circles (MSS: R = 6.85 m at 1.86 m/s)")
    return fig


def vector_field_offset(ks=(0.1, 0.3, 1.0, 3.0), r_min=1.0, r=None):
    """The VFALOS inward offset ``delta(1/r) = (2/pi) r_min atan(1/(k r))`` against the path
    radius, one line per ``k`` (a formula drawn, no experiment)."""
    import matplotlib.pyplot as plt
    r = np.geomspace(0.5, 100.0, 400) if r is None else np.asarray(r, dtype=float)
    with style():
        fig, ax = plt.subplots(figsize=(COLUMN, 2.4), layout="constrained")
        for k, ls in zip(ks, ("-", "--", "-.", ":")):
            ax.semilogx(r, vf_offset(1.0 / r, k, r_min), ls=ls, label=f"k = {k:g} 1/m")
        ax.set_xlabel("path radius r [m]")
        ax.set_ylabel(r"$\delta = r - r_v$ [m]")
        ax.set_title(f"vector-field offset, $r_{{min}}$ = {r_min:g} m")
        ax.legend(loc="upper right")
    return fig


def frames_and_signs(psi=np.deg2rad(60.0), y_e=4.0, radius=10.0, k=0.3, r_min=3.0):
    """The conventions of ``docs/theory.md`` section 1, drawn from the package's own
    geometry (a drawing, no experiment).

    Left: NED plan view (north ``x`` up, east ``y`` right) of a vessel at heading ``psi`` a
    cross-track error ``y_e`` (> 0: starboard) off a straight path along north, with its
    closest point (:func:`usvlos.paths.project`). Right: a clockwise circle of ``radius``
    (``kappa = +1/r``, centre to starboard) and the circle of radius ``r_v = r - delta`` that
    VFALOS converges to, ``delta`` being :func:`usvlos.guidance.vf_offset` for ``k``,
    ``r_min``.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> fig = frames_and_signs(y_e=4.0)
    >>> print(fig.axes[0].texts[0].get_text().splitlines()[0])
    $y_e = +4$ m > 0
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    from usvlos import paths as _paths
    line = _paths.Line((-5.0, 0.0), (25.0, 0.0))
    x, y = 8.0, y_e
    proj = _paths.project(line, np.array([x]), np.array([y]))
    xp, yp = float(proj.x_p[0]), float(proj.y_p[0])
    with style():
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(plotting.DOUBLE, 3.2),
                                     layout="constrained")
        plotting.ned_axes(a1)
        plotting.plot_path(line, ax=a1, color="0.4", label="path")
        plotting.plot_vessel(x, y, psi, ax=a1, length=3.0, beam=1.4)
        a1.plot([yp, y], [xp, x], color="C3", lw=1.2)
        a1.annotate(f"$y_e = {float(proj.y_e[0]):+.0f}$ m > 0\n(starboard)",
                    (yp + 0.5, xp - 2.5), ha="left", va="top", color="C3")
        a1.plot([y, y], [x, x + 6.0], color="0.5", lw=0.8, ls=":")
        plotting.plot_arrow(x, y, psi, length=6.0, ax=a1, color="C0")
        a1.annotate(r"$\psi$ from north", (y + 1.4, x + 4.6), color="C0")
        plotting.plot_arrow(-3.0, 0.0, float(proj.gamma_p[0]), length=5.0, ax=a1, color="0.4")
        a1.annotate(r"$\gamma_p$", (0.6, 0.0), color="0.4")
        plotting.plot_arrow(16.0, 6.5, np.deg2rad(90.0), length=3.5, ax=a1, color="C2")
        a1.annotate("current towards\n90 deg (east)", (6.5, 17.0), color="C2", fontsize=7)
        a1.set_adjustable("box")
        a1.set_xlim(-6.0, 12.0)
        a1.set_ylim(-6.0, 26.0)
        a1.set_title("NED: heading clockwise from north")
        circle = _paths.Circle((0.0, radius), radius, clockwise=True, start_angle=-np.pi / 2)
        delta = float(vf_offset(1.0 / radius, k, r_min))
        plotting.ned_axes(a2)
        plotting.plot_path(circle, ax=a2, color="0.4")
        t = np.linspace(0.0, 2.0 * np.pi, 200)
        a2.plot(radius + (radius - delta) * np.sin(t), (radius - delta) * np.cos(t),
                color="C1", ls="--")
        a2.plot([radius], [0.0], "k+")
        a2.plot([radius, radius + radius], [0.0, 0.0], color="0.4", lw=0.8)
        a2.annotate(f"r = {radius:g} m", (radius + radius / 2, 0.3), ha="center", va="bottom")
        a2.annotate(f"$r_v = r - \\delta$, $\\delta$ = {delta:.2f} m", (radius, -radius + delta + 1.5),
                    ha="center", va="bottom", color="C1")
        plotting.plot_arrow(0.0, 0.0, 0.0, length=4.0, ax=a2, color="0.4")
        a2.annotate("clockwise: $\\kappa = +1/r$,\ncentre to starboard", (0.4, 0.5),
                    xytext=(0, 0), textcoords="offset points", fontsize=7)
        a2.set_title(f"VFALOS offset: k = {k:g} 1/m, $r_{{min}}$ = {r_min:g} m")
    return fig


# ----------------------------------------------------------------------------------------
# The registry

def _tuned_laws(tuning):
    return cmp.laws_of(tuning)


#: ``{experiment: (function, (experiments it takes as arguments, in order))}``
EXPERIMENTS = {
    "turning_circles": (turning_circles, ()),
    "tuning": (cmp.default_tuning, ()),
    "paths": (lambda tuning: cmp.default_evaluation(_tuned_laws(tuning)), ("tuning",)),
    "lake": (lambda tuning: cmp.lake_study(_tuned_laws(tuning)), ("tuning",)),
    "envelopes": (lambda tuning: cmp.default_envelopes(_tuned_laws(tuning))[0], ("tuning",)),
    "kr_tables": (sf.kr_tables, ()),
    "dg_tables": (sf.delta_gamma_tables, ()),
    "sweep_4d": (sf.sweep_4d_table, ()),
    "heading_lag": (lambda: sf.heading_lag_deg(Otter(), 10.0, 1.5), ()),
    "adaptation_linear": (lambda: ada.linear_view()[:2], ()),
    "adaptation_regimes": (ada.default_regimes, ()),
    "adaptation_strong": (lambda: ada.strong_current(Otter(), ada.STRONG_SPEEDS)[0], ()),
    "regime_radius_current": (rg.radius_current_map, ()),
    "regime_direction": (rg.direction_map, ()),
    "regime_speed_radius": (rg.speed_radius_map, ()),
    "regime_strong": (rg.strong_current, ()),
}

#: ``{figure: (function, (experiments it draws, in order))}``
REGISTRY = {
    "turning_circle": (turning_circle, ("turning_circles",)),
    "vector_field_offset": (vector_field_offset, ()),
    "frames_and_signs": (frames_and_signs, ()),
    "law_comparison_tuning": (cmp.tuning_figure, ("tuning",)),
    "law_comparison_paths": (lambda paths: cmp.paths_figure(*paths), ("paths",)),
    "law_comparison_cross_track": (lambda paths: cmp.cross_track_figure(paths[0]), ("paths",)),
    "lake_monte_carlo": (lambda lake: cmp.monte_carlo_figure(lake.metrics), ("lake",)),
    "lake_plan_view": (cmp.lake_figure, ("lake",)),
    "robustness_envelope": (cmp.envelope_figure, ("envelopes",)),
    "sweep_kr_maps": (sf.kr_maps, ("kr_tables",)),
    "sweep_delta_gamma_maps": (sf.delta_gamma_maps, ("dg_tables",)),
    "sweep_4d_lines": (sf.sweep_4d_lines, ("sweep_4d",)),
    "sweep_bias_collapse": (sf.bias_collapse, ("sweep_4d", "heading_lag")),
    "adaptation_bode": (lambda lv: ada.bode_figure(*lv), ("adaptation_linear",)),
    "adaptation_regimes": (lambda rg: ada.regimes_figure(*rg), ("adaptation_regimes",)),
    "adaptation_strong_current": (ada.strong_current_figure, ("adaptation_strong",)),
    "regime_radius_current_maps": (rgf.ratio_maps, ("regime_radius_current",)),
    "regime_direction_polar": (rgf.direction_figure, ("regime_direction",)),
    "regime_speed_radius_maps": (lambda fam: rgf.ratio_maps(fam, "speed", "radius"),
                                 ("regime_speed_radius",)),
    "regime_strong_current": (lambda st: rgf.strong_current_figure(
        st, {b: rg.strong_onset(np.deg2rad(b)) for b in rg.BETA_MAX_DEG[:1]}), ("regime_strong",)),
}

#: the names of every figure that ``make figures`` writes
FIGURES = tuple(REGISTRY)


def compute(names, cache=None):
    """The experiments ``names`` and those they build on, each computed once:
    ``{experiment: data}`` (``cache`` holds and receives what is already computed)."""
    cache = {} if cache is None else cache

    def get(name, chain=()):
        if name in chain:
            raise ValueError(f"experiment {name!r} depends on itself: {' -> '.join(chain)}")
        if name not in EXPERIMENTS:
            raise ValueError(f"experiment {name!r} is not known; choose from {list(EXPERIMENTS)}")
        if name not in cache:
            fn, deps = EXPERIMENTS[name]
            cache[name] = fn(*[get(d, chain + (name,)) for d in deps])
        return cache[name]

    for n in names:
        get(n)
    return cache


def export_all(out="figures", names=None):
    """Regenerate the named figures (default: all) into ``out``; returns the files written.

    Every experiment the figures need is computed once (:func:`compute`) and handed to each
    figure that draws it."""
    import matplotlib.pyplot as plt
    names = list(FIGURES) if not names else list(names)
    unknown = [n for n in names if n not in REGISTRY]
    if unknown:
        raise ValueError(f"figures {unknown} are not known; choose from {list(FIGURES)}")
    needed = list(dict.fromkeys(d for n in names for d in REGISTRY[n][1]))
    data = compute(needed)
    files = []
    for name in names:
        fn, deps = REGISTRY[name]
        fig = fn(*[data[d] for d in deps])
        files += export(fig, name, out)
        plt.close(fig)
    return files


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m usvlos.paper.figures",
                                 description=__doc__.splitlines()[0])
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
