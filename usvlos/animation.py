"""Animation of a run or a comparison: the vessels moving along the path in a plan view, a
view that follows the first vessel, and the cross-track error growing below it.

The frames are 1280 x 720 pixels by default. Everything that does not move (the path, the axes,
the title with each law's gains and the current, the legend) is drawn once; each frame then
restores that background and draws only the moving artists (blitting). On the 2-core reference
machine a frame of the three-law U-turn took 17-18 ms of CPU for MP4 (and 19 ms more in the
ffmpeg process) and 31-32 ms for GIF, best of 2 and 3 runs in a busy and a quieter spell
(``benchmarks/bench_animation.py``, 2026-12-18). MP4 (H.264)
is written through an ffmpeg (the one the optional ``imageio-ffmpeg`` package ships, or one on
the PATH), GIF through Pillow, one frame at a time (the memory does not grow with the frames).
"""

from __future__ import annotations

import math
import numbers
import shutil
import subprocess
from pathlib import Path

import numpy as np

__all__ = ["animate", "hull_outline", "has_ffmpeg", "ffmpeg_exe", "check_options",
           "frame_count", "describe", "MAX_FPS", "MAX_FRAMES", "SIZE"]

#: the highest frame rate accepted, frames per second
MAX_FPS = 60
#: the most frames an animation may have; a longer one is refused with its frame count before
#: anything is simulated or drawn
MAX_FRAMES = 3000
#: the default frame size, pixels (width, height)
SIZE = (1280, 720)
_DPI = 100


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
        raise ValueError(f"out={str(out)!r}: MP4 needs an ffmpeg (install the extra "
                         "usvlos[video], i.e. imageio-ffmpeg, or put ffmpeg on the PATH); "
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


def ffmpeg_exe():
    """The ffmpeg executable MP4 is written with, or None: the one of the ``imageio-ffmpeg``
    package (installed with the extra ``usvlos[video]``), else an ``ffmpeg`` on the PATH."""
    try:
        import imageio_ffmpeg
    except ImportError:
        return shutil.which("ffmpeg")
    try:
        return imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError:
        return shutil.which("ffmpeg")


def has_ffmpeg():
    """Whether an ffmpeg is available (:func:`ffmpeg_exe`; needed for MP4)."""
    return ffmpeg_exe() is not None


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


def describe(file):
    """What an animation file holds, read back from it: frames, size, length and bytes.

    Examples
    --------
    >>> import tempfile
    >>> from PIL import Image
    >>> f = Path(tempfile.mkdtemp()) / "a.gif"
    >>> Image.new("RGB", (8, 4)).save(f, save_all=True, duration=100,
    ...                               append_images=[Image.new("RGB", (8, 4), "white")])
    >>> describe(f).split(", ")[:2]
    ['2 frames', '8 x 4 px']
    """
    f = Path(file)
    size = f.stat().st_size
    if f.suffix.lower() == ".gif":
        from PIL import Image
        with Image.open(f) as im:
            n, (w, h) = im.n_frames, im.size
            ms = 0
            for k in range(n):
                im.seek(k)
                ms += im.info.get("duration", 0)
        return f"{n} frames, {w} x {h} px, {ms / 1000:.1f} s, {size / 1e6:.2f} MB"
    return f"{size / 1e6:.2f} MB"


def _gif_header(size, palette):
    """A GIF89a header: screen size, the global colour table (``palette``, RGB triples padded
    to 256) and the NETSCAPE2.0 extension that loops the animation for ever."""
    import struct
    table = bytes(palette[:768]) + bytes(768 - len(palette[:768]))
    return (b"GIF89a" + struct.pack("<HHBBB", size[0], size[1], 0xF7, 0, 0) + table
            + b"!\xff\x0bNETSCAPE2.0\x03\x01" + struct.pack("<H", 0) + b"\x00")


class _GifStream:
    """A GIF written one frame at a time (Pillow's GIF encoder, one palette for all frames:
    the laws' colours, white, black and the first frame's other colours)."""

    def __init__(self, out, fps, colours=()):
        from matplotlib.colors import to_rgb
        self.fh = open(out, "wb")
        self.duration = int(round(1000.0 / fps))
        self.palette = None
        #: colours the palette holds exactly: white, black and the laws' (which the first
        #: frame may not show: boats drawn over each other at the start)
        self.exact = [(255, 255, 255), (0, 0, 0)] + [
            tuple(int(round(255 * v)) for v in to_rgb(c)) for c in colours]

    def write(self, rgba, size):
        from PIL import GifImagePlugin, Image
        im = Image.frombuffer("RGBA", size, rgba, "raw", "RGBA", 0, 1).convert("RGB")
        if self.palette is None:
            # the first frame's colours (median cut) and pure white and black; every frame,
            # the first included, is then mapped through the same palette
            free = 256 - len(self.exact)
            colours = im.quantize(colors=free, method=Image.Quantize.MEDIANCUT,
                                  dither=Image.Dither.NONE).getpalette()[:3 * free]
            self.palette = Image.new("P", (1, 1))
            self.palette.putpalette([v for c in self.exact for v in c] + colours)
            self.fh.write(_gif_header(im.size, self.palette.getpalette()))
        frame = im.quantize(palette=self.palette, dither=Image.Dither.NONE)
        for chunk in GifImagePlugin.getdata(frame, duration=self.duration, disposal=1):
            self.fh.write(chunk)

    def close(self):
        if self.palette is not None:
            self.fh.write(b";")
        self.fh.close()


class _Mp4Stream:
    """An H.264 MP4 written by an ffmpeg reading raw RGBA frames from a pipe."""

    def __init__(self, out, fps, size):
        w, h = size
        cmd = [ffmpeg_exe(), "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgba",
               "-s", f"{w}x{h}", "-r", str(fps), "-i", "-", "-an", "-c:v", "libx264",
               "-pix_fmt", "yuv420p", "-preset", "veryfast", "-crf", "23",
               "-movflags", "+faststart", str(out)]
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE)

    def write(self, rgba, size):
        self.proc.stdin.write(rgba)

    def close(self):
        self.proc.stdin.close()
        err = self.proc.stderr.read().decode(errors="replace").strip()
        self.proc.stderr.close()
        if self.proc.wait() != 0:
            raise RuntimeError(f"ffmpeg failed to write the MP4: {err}")


def _check_size(size):
    ok = (isinstance(size, tuple) and len(size) == 2
          and all(isinstance(v, numbers.Integral) and not isinstance(v, (bool, np.bool_))
                  and 320 <= v <= 3840 and v % 2 == 0 for v in size))
    if not ok:
        raise ValueError(f"size={size!r} must be (width, height) in pixels: even whole numbers "
                         "in [320, 3840]")


def animate(results, out, fps=10, speedup=10.0, length=None, size=SIZE, gains=None,
            follow=15.0):
    """Animate one result or a ``{label: Result}`` comparison to ``out`` (.mp4 or .gif).

    The frame shows the whole plan view (left), a view of ``follow`` m around the first run's
    vessel that moves with it (top right) and the cross-track errors against time (bottom
    right); the title gives each law with its gains and the current, the legend sits beside
    the views (not on a track) and stays put. Each law keeps its colour and line style of
    every other figure (:func:`usvlos.plotting.law_style`).

    Parameters
    ----------
    results : Result or dict of str to Result
        Runs to draw (run 0 of each); they must share a path to read well.
    out : str or Path
        Output file; ``.mp4`` (needs an ffmpeg, :func:`has_ffmpeg`) or ``.gif`` (Pillow).
    fps : int
        Frames per second of the output, 1 to :data:`MAX_FPS`.
    speedup : float
        Simulated seconds per second of animation; at most :data:`MAX_FRAMES` frames in all
        (see :func:`check_options`).
    length : float, optional
        Hull length drawn, m (default: the vessel's, or 2 m).
    size : (int, int)
        Frame size, pixels (default :data:`SIZE`, 1280 x 720).
    gains : dict of str to str, optional
        Where each run's gains come from, for the title (``{"VFALOS": "tuned gains"}``).
    follow : float
        Half width of the following view, m.

    Returns
    -------
    list of str
        The files written.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from usvlos import plotting

    if not isinstance(results, dict):
        results = {plotting.law_label(getattr(results.law, "name", "run")): results}
    if not results:
        raise ValueError("results is empty: nothing to animate")
    out = Path(out)
    fmt = out.suffix.lower()
    check_options(out, fps, speedup)
    _check_size(size)
    if (isinstance(follow, (bool, np.bool_)) or not isinstance(follow, numbers.Real)
            or not math.isfinite(follow) or follow <= 0):
        raise ValueError(f"follow={follow!r} must be a half width > 0 m")
    if length is not None and (isinstance(length, (bool, np.bool_))
                               or not isinstance(length, numbers.Real)
                               or not math.isfinite(length) or length <= 0):
        raise ValueError(f"length={length!r} must be None or a hull length > 0 m")
    gains = dict(gains or {})
    unknown = sorted(set(gains) - set(results))
    if unknown:
        raise ValueError(f"gains names {unknown}, which are not among the results "
                         f"{list(results)}")
    first = next(iter(results.values()))
    hull = length if length is not None else getattr(first.scenario.vessel, "length", 2.0)
    runs = {}
    for k, r in results.items():
        d = r.run(0)
        ok = np.isfinite(d["t"].to_numpy())
        runs[k] = {c: d[c].to_numpy()[ok] for c in ("t", "x", "y", "psi", "y_e")}
    t_end = max(d["t"][-1] for d in runs.values())
    check_options(out, fps, speedup, duration=t_end)
    times = np.arange(frame_count(t_end, fps, speedup)) * (speedup / fps)

    names = plotting.draw_order(runs)
    others = [n for n in names if n.lower() not in plotting.LAW_STYLES]
    styles = {n: plotting.law_style(n, others.index(n) if n in others else 0) for n in names}
    lead = next(iter(runs))
    path = first.scenario.path
    pts = path.sample(0.25)
    px, py = pts["x"].to_numpy(), pts["y"].to_numpy()
    if path.closed:
        px, py = np.append(px, px[0]), np.append(py, py[0])

    w, h = size
    rc = {"font.size": 12 * h / 720, "axes.titlesize": 12 * h / 720,
          "legend.fontsize": 11 * h / 720, "figure.titlesize": 12 * h / 720}
    with plt.rc_context(rc):
        fig = plt.figure(figsize=(w / _DPI, h / _DPI), dpi=_DPI)
        grid = fig.add_gridspec(2, 3, width_ratios=(1.0, 1.0, 0.34), height_ratios=(1.25, 1.0),
                                left=0.06, right=0.985, bottom=0.09, top=0.83,
                                wspace=0.3, hspace=0.42)
        ax = fig.add_subplot(grid[:, 0])
        af = fig.add_subplot(grid[0, 1])
        ay = fig.add_subplot(grid[1, 1:])
        # the whole plan view, fixed
        ax.plot(py, px, color="0.55", ls="--", lw=1.0, label="path")
        xs = np.concatenate([d["x"] for d in runs.values()] + [px])
        ys = np.concatenate([d["y"] for d in runs.values()] + [py])
        pad = 0.04 * max(xs.max() - xs.min(), ys.max() - ys.min(), 1.0) + hull
        ax.set_aspect("equal", adjustable="datalim")
        ax.margins(0.0)
        ax.update_datalim([(ys.min() - pad, xs.min() - pad), (ys.max() + pad, xs.max() + pad)])
        ax.autoscale_view()
        ax.set_xlabel("east y [m]")
        ax.set_ylabel("north x [m]")
        ax.set_title("plan view")
        # the following view: positions relative to the lead vessel, fixed limits
        af.set_xlim(-follow, follow)
        af.set_ylim(-follow, follow)
        af.set_aspect("equal", adjustable="box")
        af.set_xlabel(f"east of {lead}'s boat [m]")
        af.set_ylabel("north of it [m]")
        af.set_title(f"following {lead} ({2 * follow:g} m across)")
        af.axhline(0.0, color="0.85", lw=0.6, zorder=0)
        af.axvline(0.0, color="0.85", lw=0.6, zorder=0)
        # cross-track errors
        ye = np.concatenate([d["y_e"] for d in runs.values()])
        lim = max(1.0, float(np.nanmax(np.abs(ye))) * 1.1)
        ay.set_xlim(0.0, t_end)
        ay.set_ylim(-lim, lim)
        ay.axhline(0.0, color="0.6", lw=0.8)
        ay.set_xlabel("t [s]")
        ay.set_ylabel("$y_e$ [m] (> 0 starboard)")
        ay.set_title("cross-track error")

        moving = []
        frel, = af.plot([], [], color="0.55", ls="--", lw=1.0)
        moving.append(frel)
        arts = {}
        for n in names:
            st = styles[n]
            trail, = ax.plot([], [], label=n, **st)
            boat, = ax.fill([], [], color=st["color"], zorder=5)
            ftrail, = af.plot([], [], **st)
            fboat, = af.fill([], [], color=st["color"], zorder=5)
            trace, = ay.plot([], [], **st)
            arts[n] = (trail, boat, ftrail, fboat, trace)
            moving.extend(arts[n])
        clock = af.text(0.03, 0.95, "", transform=af.transAxes, va="top",
                        bbox=dict(facecolor="white", edgecolor="0.7", alpha=0.9))
        moving.append(clock)
        handles = [arts[n][0] for n in runs] + ax.lines[:1]
        fig.legend(handles, list(runs) + ["path"], loc="center left",
                   bbox_to_anchor=(grid[0, 2].get_position(fig).x0, 0.66), frameon=True)
        lines = []
        for n, r in results.items():
            what = gains.get(n)
            lines.append(f"{n} ({what or 'gains'}: {plotting.law_gains(r.law)})")
        fig.suptitle("\n".join(lines + [plotting.current_text(first.scenario.current)
                                        + f"; {speedup:g}x real time"]), y=0.985)
        for a in moving:
            a.set_animated(True)

        canvas = fig.canvas
        canvas.draw()
        background = canvas.copy_from_bbox(fig.bbox)
        index = {n: np.clip(np.searchsorted(d["t"], times, side="right") - 1, 0, len(d["t"]) - 1)
                 for n, d in runs.items()}
        # the growing lines at about 10 samples per simulated second, the current point last
        step = {n: max(1, int(round(0.1 / max(float(np.median(np.diff(d["t"]))), 1e-9))))
                if len(d["t"]) > 1 else 1 for n, d in runs.items()}
        lx, ly = runs[lead]["x"], runs[lead]["y"]
        near = 2.0 * follow * math.sqrt(2.0)
        out.parent.mkdir(parents=True, exist_ok=True)
        writer = (_GifStream(out, fps, [styles[n]["color"] for n in names]) if fmt == ".gif"
                  else _Mp4Stream(out, fps, size))
        try:
            for j, t in enumerate(times):
                canvas.restore_region(background)
                c0, c1 = lx[index[lead][j]], ly[index[lead][j]]
                keep = (np.abs(px - c0) < near) & (np.abs(py - c1) < near)
                frel.set_data(np.where(keep, py - c1, np.nan), np.where(keep, px - c0, np.nan))
                for n in names:
                    d, k = runs[n], index[n][j]
                    trail, boat, ftrail, fboat, trace = arts[n]
                    sub = np.append(np.arange(0, k, step[n]), k)
                    trail.set_data(d["y"][sub], d["x"][sub])
                    hn, he = hull_outline(d["x"][k], d["y"][k], d["psi"][k], hull)
                    boat.set_xy(np.column_stack([he, hn]))
                    fboat.set_xy(np.column_stack([he - c1, hn - c0]))
                    k0 = max(0, int(np.searchsorted(d["t"], d["t"][k] - 4.0 * follow)))
                    ftrail.set_data(d["y"][k0:k + 1] - c1, d["x"][k0:k + 1] - c0)
                    trace.set_data(d["t"][sub], d["y_e"][sub])
                clock.set_text(f"t = {t:6.1f} s")
                for a in moving:
                    fig.draw_artist(a)
                writer.write(canvas.buffer_rgba(), size)
        finally:
            writer.close()
            plt.close(fig)
    return [str(out)]
