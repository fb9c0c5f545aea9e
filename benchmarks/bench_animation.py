"""CPU per frame and file size of ``usvlos.animation.animate`` (issue 18: at most 0.05 s a frame).

Scenario: the U-turn scenario file with the tuned TLOS, VFILOS and VFALOS of notebook 04 (the
``usvlos animate uturn --laws tlos,vfilos,vfalos`` of the command line), 1280 x 720 frames at
10 fps. The runs end at the end of the path (about 91 s), so ``--speedup 2`` gives about 460
frames. The simulations are run before the clock starts.

Prints, for each format (MP4 where an ffmpeg is available, GIF), the best of ``--repeat``
calls (the machine is shared: the least disturbed figure):

- the CPU time of this process per frame, everything ``animate`` does included (the first,
  full draw of the figure, then each frame's blitting and encoding, and the file writing);
- for MP4, the CPU time of the ffmpeg child per frame besides (it encodes H.264 in its own
  process);
- the wall time per frame, the frame count, the frame size and the file size.

Run: ``python benchmarks/bench_animation.py [--repeat 3] [--speedup 2]``.
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time
from pathlib import Path

import usvlos as ul
from usvlos import animation
from usvlos.paper.comparison import tuned_laws

LAWS = ("tlos", "vfilos", "vfalos")


def _children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--speedup", type=float, default=2.0)
    ap.add_argument("--fps", type=int, default=10)
    args = ap.parse_args()

    scenario, _ = ul.load_scenario("uturn")
    laws = tuned_laws(scenario.path, LAWS)
    results = {n.upper(): ul.simulate(scenario, law) for n, law in laws.items()}
    gains = {n: "tuned gains" for n in results}
    # the last logged time of the longest run: what animate() draws frames up to
    t_end = max(float(r.run(0)["t"].max()) for r in results.values())
    formats = (["mp4"] if animation.has_ffmpeg() else []) + ["gif"]
    if "mp4" not in formats:
        print("no ffmpeg (install usvlos[video]): MP4 not measured")
    folder = Path(tempfile.mkdtemp(prefix="usvlos-bench-animation-"))
    print(f"U-turn, {', '.join(results)} (tuned), {args.fps} fps, speedup {args.speedup:g}, "
          f"frames {animation.SIZE[0]} x {animation.SIZE[1]}; best of {args.repeat}")
    for fmt in formats:
        best = None
        for _ in range(args.repeat):
            out = folder / f"uturn.{fmt}"
            c0, k0, w0 = time.process_time(), _children_cpu(), time.perf_counter()
            animation.animate(results, out, fps=args.fps, speedup=args.speedup, gains=gains)
            c1, k1, w1 = time.process_time(), _children_cpu(), time.perf_counter()
            n = animation.frame_count(t_end, args.fps, args.speedup)
            row = ((c1 - c0) / n, (k1 - k0) / n, (w1 - w0) / n, n, out.stat().st_size)
            best = row if best is None or row[0] < best[0] else best
        cpu, child, wall, n, size = best
        extra = f", ffmpeg {1e3 * child:.1f} ms" if fmt == "mp4" else ""
        print(f"{fmt}: {1e3 * cpu:.1f} ms CPU per frame (this process){extra}; wall "
              f"{1e3 * wall:.1f} ms per frame; {n} frames, {size / 1e6:.2f} MB "
              f"({animation.describe(out)})")


if __name__ == "__main__":
    main()
