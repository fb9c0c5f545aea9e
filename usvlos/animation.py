"""Animation of a run or a comparison: the vessel outline moving along the path, with the
cross-track error trace growing beside it. GIF through Pillow; MP4 where ffmpeg exists.
"""

from __future__ import annotations

import math
import numbers
import shutil
from pathlib import Path

import numpy as np

__all__ = ["animate", "hull_outline", "has_ffmpeg", "check_options", "frame_count",
           "MAX_FPS", "MAX_FRAMES"]

#: the highest frame rate accepted, frames per second
MAX_FPS = 60
#: the most frames an animation may have (about a minute to render at 100 dpi); a longer
#: one is refused with its frame count before anything is simulated or drawn
MAX_FRAMES = 3000


def frame_count(duration, fps, speedup):
    """Frames of an animation of ``duration`` simulated seconds: ``duration fps / speedup + 1``.

    Examples
    --------
    >>> frame_count(400.0, 10, 10.0)
    401
    """
    return int(math.floor(duration * fps / speedup + 1e-9)) + 1


def check_options(out, fps, speedup, duration=None):
    """Refuse an output file, frame rate or speed-up that :func:`animate` cannot honour, before
    the work starts: the format (.gif, or .mp4 with ffmpeg), ``1 <= fps <= MAX_FPS``, a finite
    ``speedup > 0`` and, given the simulated ``duration``, at most :data:`MAX_FRAMES` frames.

    Examples
    --------
    >>> check_options("run.gif", 10, 10.0, duration=400.0)
    >>> check_options("run.gif", 10, 1e-6, duration=400.0)
    Traceback (most recent call last):
    ...
    ValueError: speedup=1e-06 with fps=10 gives 4000000001 frames for 400 s; at most 3000 are allowed (raise speedup to at least 1.334 or lower fps)
    """
    out = Path(out)
    fmt = out.suffix.lower()
    if not str(out) or fmt not in (".gif", ".mp4"):
        raise ValueError(f"out={str(out)!r}: the animation format must be .gif or .mp4")
    if fmt == ".mp4" and not has_ffmpeg():
        raise ValueError(f"out={str(out)!r}: MP4 needs ffmpeg, which is not on the PATH; "
                         "write a .gif instead")
    if (isinstance(fps, (bool, np.bool_)) or not isinstance(fps, numbers.Integral)
            or not 1 <= fps <= MAX_FPS):
        raise ValueError(f"fps={fps!r} must be a whole number in [1, {MAX_FPS}]")
    if (isinstance(speedup, (bool, np.bool_)) or not isinstance(speedup, numbers.Real)
            or not math.isfinite(speedup) or not speedup > 0):
        raise ValueError(f"speedup={speedup!r} must be a finite number > 0 (simulated s per s)")
    if duration is not None:
        n = frame_count(duration, fps, speedup)
        if n > MAX_FRAMES:
            need = duration * fps / (MAX_FRAMES - 1)
            raise ValueError(f"speedup={speedup!r} with fps={fps!r} gives {n} frames for "
                             f"{duration:g} s; at most {MAX_FRAMES} are allowed (raise speedup "
                             f"to at least {math.ceil(need * 1000) / 1000:g} or lower fps)")


def has_ffmpeg():
    """Whether an ``ffmpeg`` executable is on the PATH (needed for MP4)."""
    return shutil.which("ffmpeg") is not None


def hull_outline(x, y, psi, length=2.0, beam=1.08):
    """Plan-view outline of a twin-hull boat at ``(x, y, psi)``: (north, east) arrays.

    Examples
    --------
    >>> n, e = hull_outline(0.0, 0.0, 0.0)
    >>> print(f"bow at north {n.max():.2f} m, beam {e.max() - e.min():.2f} m")
    bow at north 1.00 m, beam 1.08 m
    """
    L, B = length / 2.0, beam / 2.0
    # body frame (forward, starboard): a pointed bow, square stern
    fwd = np.array([-L, 0.6 * L, L, 0.6 * L, -L, -L])
    stb = np.array([-B, -B, 0.0, B, B, -B])
    c, s = np.cos(psi), np.sin(psi)
    return x + c * fwd - s * stb, y + s * fwd + c * stb


def animate(results, out, fps=10, speedup=10.0, length=None):
    """Animate one result or a ``{label: Result}`` comparison to ``out`` (.gif or .mp4).

    Parameters
    ----------
    results : Result or dict of str to Result
        Runs to draw (run 0 of each); they must share a path to read well.
    out : str or Path
        Output file; ``.gif`` (Pillow) or ``.mp4`` (needs ffmpeg).
    fps : int
        Frames per second of the output, 1 to :data:`MAX_FPS`.
    speedup : float
        Simulated seconds per second of animation; at most :data:`MAX_FRAMES` frames in all
        (see :func:`check_options`).
    length : float, optional
        Hull length drawn, m (default: the vessel's, or 2 m).

    Returns
    -------
    list of str
        The files written.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter

    from usvlos import plotting

    if not isinstance(results, dict):
        results = {getattr(results.law, "name", "run"): results}
    if not results:
        raise ValueError("results is empty: nothing to animate")
    out = Path(out)
    fmt = out.suffix.lower()
    check_options(out, fps, speedup)
    runs = {k: r.run(0) for k, r in results.items()}
    first = next(iter(results.values()))
    if length is not None and (isinstance(length, (bool, np.bool_))
                               or not isinstance(length, numbers.Real)
                               or not math.isfinite(length) or length <= 0):
        raise ValueError(f"length={length!r} must be None or a hull length > 0 m")
    hull = length if length is not None else getattr(first.scenario.vessel, "length", 2.0)
    t_end = max(d["t"].iloc[-1] for d in runs.values())
    check_options(out, fps, speedup, duration=t_end)
    frames = np.arange(0.0, t_end + 1e-9, speedup / fps)
    with plotting.style():
        fig, (ax, ay) = plt.subplots(1, 2, figsize=(plotting.DOUBLE, 3.2),
                                     gridspec_kw=dict(width_ratios=(1.2, 1)))
        plotting.plot_path(first.scenario.path, ax=ax)
        ax.set_aspect("equal", adjustable="box")     # fixed limits below: keep them
        artists = []
        for i, (label, d) in enumerate(runs.items()):
            color = f"C{i}"
            trail, = ax.plot([], [], color=color, label=label)
            boat, = ax.fill([], [], color=color, alpha=0.8)
            trace, = ay.plot([], [], color=color, label=label)
            artists.append((d, trail, boat, trace))
        xs = np.concatenate([d["x"] for d in runs.values()])
        ys = np.concatenate([d["y"] for d in runs.values()])
        ax.set_xlim(ys.min() - 5, ys.max() + 5)
        ax.set_ylim(xs.min() - 5, xs.max() + 5)
        ye = np.concatenate([d["y_e"] for d in runs.values()])
        lim = max(1.0, float(np.nanmax(np.abs(ye))) * 1.1)
        ay.set_xlim(0, t_end)
        ay.set_ylim(-lim, lim)
        ay.axhline(0, color="0.6", linewidth=0.8)
        ay.set_xlabel("t [s]")
        ay.set_ylabel("$y_e$ [m] (> 0 starboard)")
        ax.legend(loc="best")
        title = ax.set_title("t = 0.0 s")

        def draw(t):
            for d, trail, boat, trace in artists:
                k = int(np.searchsorted(d["t"].to_numpy(), t, side="right")) - 1
                k = max(0, min(k, len(d) - 1))
                trail.set_data(d["y"].to_numpy()[:k + 1], d["x"].to_numpy()[:k + 1])
                n, e = hull_outline(d["x"].iloc[k], d["y"].iloc[k], d["psi"].iloc[k], hull)
                boat.set_xy(np.column_stack([e, n]))
                trace.set_data(d["t"].to_numpy()[:k + 1], d["y_e"].to_numpy()[:k + 1])
            title.set_text(f"t = {t:.1f} s")
            return [a for _, *arts in artists for a in arts] + [title]

        anim = FuncAnimation(fig, draw, frames=frames, blit=False)
        out.parent.mkdir(parents=True, exist_ok=True)
        writer = PillowWriter(fps=fps) if fmt == ".gif" else FFMpegWriter(fps=fps)
        anim.save(out, writer=writer, dpi=100)
    plt.close(fig)
    return [str(out)]
