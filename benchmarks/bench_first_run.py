"""A new user's first minutes: compile times from an empty cache, the warm start, the import.

Each figure is measured in fresh processes, with ``NUMBA_CACHE_DIR`` set to a new temporary
folder (an empty compile cache; removed at the end):

- the first ``usvlos simulate uturn --out run.csv --plot run.png`` (compiles the package's
  kernels, the loop of the Otter and the law VFALOS), its wall time and when its first word
  (what it compiles) reached stderr;
- each further built-in law, ``usvlos simulate uturn --law NAME`` (compiles that law only);
- a law declared in a script (``__main__``: no on-disk cache, so it is compiled in every
  process), its first ``simulate`` in a new process, and the whole script;
- warm: ``usvlos simulate uturn --out run.csv --plot run.png`` again;
- ``import usvlos``: CPU time above a bare interpreter (best of 5).

Targets (issue 20): first run <= 20 s, each further law <= 5 s, own-law script <= 5 s, a
law declared in a script or notebook recompiled in a new process <= 3 s, warm run <= 2 s,
import <= 0.5 s of CPU. The machine is shared: the CPU times are printed with the wall times.

Run: ``python benchmarks/bench_first_run.py``. With ``--warm``, only the warm figures, in the
cache in use (after one untimed run that compiles what it lacks), best of ``--repeat``
(default 3) fresh processes:
``import usvlos`` (CPU), ``usvlos --help`` and ``usvlos simulate uturn --out run.csv --plot
run.png`` (wall and CPU), and which of scipy's heavy subpackages, pandas and matplotlib that
run imported.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time

LAWS = ("los", "ilos", "alos", "tlos", "vfilos", "nelson")
TARGETS = dict(first=20.0, law=5.0, script=5.0, script_law=3.0, warm=2.0, import_cpu=0.5)

_CLI = "import sys; from usvlos.cli import main; sys.exit(main(sys.argv[1:]))"

_SCRIPT = textwrap.dedent('''
    import time
    t0 = time.perf_counter()
    import math
    from dataclasses import dataclass
    import usvlos as ul
    from usvlos.guidance import GuidanceLaw, param

    @dataclass(frozen=True, eq=False)
    class CurvatureLOS(GuidanceLaw):
        """LOS with a feed-forward of the path curvature."""
        delta: float = param(5.0, low=0.0, low_open=True, doc="lookahead, m")
        k_ff: float = param(1.0, low=0.0, doc="feed-forward gain")

        @staticmethod
        def heading(p, x, g):
            return g.gamma_p - math.atan(g.y_e / p.delta) + p.k_ff * math.atan(g.kappa * p.delta)

    path = ul.paths.Waypoints([(0, 0), (60, 0), (60, 40), (0, 40)], turn_radius=12.0)
    t1 = time.perf_counter()
    res = ul.simulate(ul.vessels.Otter(), path, CurvatureLOS(k_ff=0.5), duration=120.0,
                      initial=dict(y=5.0))
    t2 = time.perf_counter()
    print(f"{res.metrics()['mean_abs_ye'][0]:.3f} {t2 - t1:.3f} {t2 - t0:.3f}")
''')


def _run(argv, env, cwd):
    """Wall time, CPU time of the child, time to its first stderr line, stdout."""
    t0 = time.perf_counter()
    r0 = os.times()
    proc = subprocess.Popen(argv, env=env, cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    first = proc.stderr.readline()
    t_first = time.perf_counter() - t0 if first else float("nan")
    out, err = proc.communicate()
    wall = time.perf_counter() - t0
    r1 = os.times()
    cpu = (r1.children_user - r0.children_user) + (r1.children_system - r0.children_system)
    if proc.returncode != 0:
        raise RuntimeError(f"{argv} failed ({proc.returncode}): {first}{err}")
    return wall, cpu, t_first, out, (first + err).strip()


def _import_cpu(env, repeat=5):
    code = ("import os, sys; t = os.times(); "
            "{imp}; u = os.times(); print(u.user + u.system)")
    best = {}
    for what, imp in (("bare", "pass"), ("usvlos", "import usvlos")):
        best[what] = min(float(subprocess.run([sys.executable, "-c", code.format(imp=imp)],
                                              env=env, capture_output=True, text=True,
                                              check=True).stdout) for _ in range(repeat))
    return best["usvlos"] - best["bare"]


_LOADED = ("import sys; from usvlos.cli import main; main(sys.argv[1:]); "
           "heavy = ('scipy.signal', 'scipy.stats', 'scipy.optimize', 'scipy.integrate', "
           "'control', 'pandas', 'matplotlib.pyplot'); "
           "print('loaded:', ' '.join(m for m in heavy if m in sys.modules) or 'none')")


def warm_figures(repeat=3):
    """The warm start in the cache in use: best wall and CPU time of ``repeat`` processes."""
    env = dict(os.environ, MPLBACKEND="Agg")
    work = tempfile.mkdtemp(prefix="usvlos-bench-warm-")
    files = ["--out", "run.csv", "--plot", "run.png"]
    try:
        _run([sys.executable, "-c", _CLI, "simulate", "uturn"] + files, env, work)  # compiles
        runs = [_run([sys.executable, "-c", _CLI, "simulate", "uturn"] + files, env, work)
                for _ in range(repeat)]
        print(f"warm 'usvlos simulate uturn --out --plot': {min(r[0] for r in runs):.2f} s wall, "
              f"{min(r[1] for r in runs):.2f} s CPU, best of {repeat} "
              f"(target {TARGETS['warm']} s wall)")
        helps = [_run([sys.executable, "-c", _CLI, "--help"], env, work) for _ in range(repeat)]
        print(f"'usvlos --help': {min(r[0] for r in helps):.2f} s wall, "
              f"{min(r[1] for r in helps):.2f} s CPU")
        out = _run([sys.executable, "-c", _LOADED, "simulate", "uturn"] + files, env, work)[3]
        print(f"  the warm simulate {out.splitlines()[-1]}")
        print(f"import usvlos: {_import_cpu(env, repeat=max(repeat, 5)):.2f} s CPU above a bare "
              f"interpreter (target {TARGETS['import_cpu']} s)")
    finally:
        shutil.rmtree(work, ignore_errors=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--warm", action="store_true",
                    help="only the warm figures, in the cache in use")
    ap.add_argument("--repeat", type=int, default=3, help="processes per warm figure")
    args = ap.parse_args(argv)
    if args.warm:
        warm_figures(args.repeat)
        return 0
    cache = tempfile.mkdtemp(prefix="usvlos-bench-first-")
    work = tempfile.mkdtemp(prefix="usvlos-bench-first-out-")
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, MPLBACKEND="Agg")
    cli = [sys.executable, "-c", _CLI, "simulate", "uturn"]
    files = ["--out", "run.csv", "--plot", "run.png"]
    try:
        wall, cpu, t_word, _, err = _run(cli + files, env, work)
        print(f"empty cache, first 'usvlos simulate uturn --out --plot': {wall:.1f} s wall, "
              f"{cpu:.1f} s CPU, first word after {t_word:.1f} s (target {TARGETS['first']} s)")
        print(f"  it said: {err.splitlines()[0] if err else '(nothing)'}")
        for law in LAWS:
            wall, cpu, _, _, _ = _run(cli + ["--law", law], env, work)
            print(f"further law {law:7s}: {wall:.1f} s wall, {cpu:.1f} s CPU "
                  f"(target {TARGETS['law']} s)")
        script = os.path.join(work, "own_law.py")
        with open(script, "w") as f:
            f.write(_SCRIPT)
        for attempt in ("first", "again"):
            wall, cpu, _, out, _ = _run([sys.executable, script], env, work)
            _, t_sim, t_all = (float(v) for v in out.split())
            print(f"law declared in a script ({attempt} process): its first simulate "
                  f"{t_sim:.1f} s (target {TARGETS['script_law']} s), the script {t_all:.1f} s "
                  f"(target {TARGETS['script']} s), {wall:.1f} s wall and {cpu:.1f} s CPU with "
                  "the interpreter")
        wall, cpu, _, _, _ = _run(cli + files, env, work)
        print(f"warm 'usvlos simulate uturn --out --plot': {wall:.1f} s wall, {cpu:.1f} s CPU "
              f"(target {TARGETS['warm']} s)")
        wall, cpu, _, _, _ = _run([sys.executable, "-c", _CLI, "--help"], env, work)
        print(f"'usvlos --help': {wall:.2f} s wall, {cpu:.2f} s CPU")
        print(f"import usvlos: {_import_cpu(env):.2f} s CPU above a bare interpreter "
              f"(target {TARGETS['import_cpu']} s)")
    finally:
        shutil.rmtree(cache, ignore_errors=True)
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
