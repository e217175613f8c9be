"""Benchmark of long-clip alignment: time and peak memory against length, and the DTW kernels.

Run ``nice -n 10 python benchmarks/bench_align_scale.py`` (options: ``--sizes``,
``--warps``, ``--no-fit``, ``--no-dtw``, ``--cli``, ``--write-docs PATH``). It prints Markdown
tables (and with ``--write-docs`` writes them to PATH):

1. Alignment (:func:`explorer.align.motions.align_motions`, the default ``band="auto"``)
   of the Xia jump pair tiled to about 1k, 10k and 50k frames, each case in its own
   process (peak resident memory is that process's ``ru_maxrss``), with the growth
   exponent of time and memory between consecutive sizes (1 = linear).
2. ``explorer fit`` (the command line, shared warp) on the same tiled pairs written
   as BVH files to a temporary folder.
3. The DTW dynamic program alone at 150, 1,500 and 5,000 frames: the compiled kernel,
   the plain compiled recursion of ``benchmarks/plain_dtw.py`` (the anchor: the ratio
   compiled / plain), the numpy fallback and dtw-python's ``asymmetric`` pattern (the same
   recursion; ``pip install dtw-python``, optional), with whether paths and costs agree.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.doc_tables import Recorder, add_write_docs, write_docs  # noqa: E402

report = Recorder()
"""Prints the tables and keeps them for ``--write-docs``."""

DATA = Path(os.environ.get("EXPLORER_SHARED_DATA", Path(__file__).resolve().parents[2] / "shared" / "data"))
PAIR = ("xia/neutral_16_000.bvh", "xia/childlike_16_000.bvh")

ALIGN_CASE = """
import json, resource, sys, time
import numpy as np
from explorer.formats.bvh import read_bvh
from explorer.motion.motion import Motion
from explorer.align.motions import align_motions
frames, warp, adult, child = int(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4]
a, c = read_bvh(adult).to_motion(), read_bvh(child).to_motion()
k = max(1, round(frames / a.n_frames))
a, c = (Motion(m.skeleton, np.tile(m.positions, (k, 1, 1)), m.fps, name=m.name) for m in (a, c))
start = time.perf_counter()
result = align_motions(a, c, warp=warp)
seconds = time.perf_counter() - start
print(json.dumps({"adult": a.n_frames, "child": c.n_frames, "band": result.results[0].band,
                  "rounds": result.iterations, "seconds": seconds,
                  "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def run_measured(cmd: list[str], env: dict | None = None) -> tuple[str, float, float]:
    """Run a command; its stdout, wall seconds and peak resident MB (``wait4``'s rusage)."""
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        start = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=out, stderr=err, text=True, env=env)
        _, status, usage = os.wait4(proc.pid, 0)
        seconds = time.perf_counter() - start
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        text, problem = out.read(), err.read()
    if proc.returncode != 0:
        last = problem.strip().splitlines()[-1] if problem.strip() else "?"
        raise RuntimeError(f"{' '.join(cmd[:3])} failed: {last}")
    return text, seconds, usage.ru_maxrss / 1024


def exponent(x0: float, x1: float, y0: float, y1: float) -> str:
    if min(x0, x1, y0, y1) <= 0 or x0 == x1:
        return "-"
    return f"{math.log(y1 / y0) / math.log(x1 / x0):.2f}"


def bench_alignment(sizes, warps, env) -> None:
    report("\n### Alignment (align_motions, band='auto'), Xia jump pair tiled\n")
    report("| warp | frames (adult x child) | band | rounds | s | peak MB | time exp. | memory exp. |")
    report("|---|---|---|---|---|---|---|---|")
    adult, child = (str(DATA / p) for p in PAIR)
    for warp in warps:
        previous = None
        for frames in sizes:
            out, _, _ = run_measured([sys.executable, "-c", ALIGN_CASE, str(frames), warp, adult, child], env)
            r = json.loads(out.strip().splitlines()[-1])
            t_exp = m_exp = "-"
            if previous is not None:
                t_exp = exponent(previous["adult"], r["adult"], previous["seconds"], r["seconds"])
                m_exp = exponent(previous["adult"], r["adult"], previous["rss_mb"], r["rss_mb"])
            band = "full" if r["band"] is None else f"+-{r['band']}"
            report(
                f"| {warp} | {r['adult']:,} x {r['child']:,} | {band} | {r['rounds']} | {r['seconds']:.1f} "
                f"| {r['rss_mb']:.0f} | {t_exp} | {m_exp} |",
                flush=True,
            )
            previous = r


def tiled_files(folder: Path, frames: int) -> tuple[Path, Path]:
    """The Xia jump pair tiled to about ``frames`` frames, as BVH files in ``folder``."""
    from explorer.formats.bvh import BvhData, read_bvh, write_bvh

    out = []
    k = max(1, round(frames / read_bvh(DATA / PAIR[0]).n_frames))  # both tiled k times
    for name in PAIR:
        data = read_bvh(DATA / name)
        path = folder / f"{Path(name).stem}_x{k}.bvh"
        if not path.exists():
            write_bvh(path, BvhData(data.skeleton, np.tile(data.values, (k, 1)), data.frame_time, path.name))
        out.append(path)
    return out[0], out[1]


def bench_cli(sizes, env, fit: bool) -> None:
    exe = Path(sys.executable).with_name("explorer")
    title = "`explorer align` and `explorer fit`" if fit else "`explorer align`"
    report(f"\n### The command line ({title}), tiled BVH files\n")
    report("| command | frames | s | peak MB | time exp. | memory exp. |")
    report("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        commands = ["align"] + (["fit"] if fit else [])
        for command in commands:
            previous = None
            for frames in sizes:
                adult, child = tiled_files(Path(tmp), frames)
                if command == "align":
                    cmd = [str(exe), "align", str(adult), str(child)]
                else:
                    cmd = [str(exe), "fit", "--pair", str(adult), str(child), "-o", f"{tmp}/m.npz", "--quiet"]
                _, seconds, rss = run_measured(cmd, env)
                n = len(adult.read_text().split("MOTION", 1)[1].splitlines()) - 3  # frames
                t_exp = m_exp = "-"
                if previous is not None:
                    t_exp = exponent(previous[0], n, previous[1], seconds)
                    m_exp = exponent(previous[0], n, previous[2], rss)
                report(f"| {command} | {n:,} | {seconds:.1f} | {rss:.0f} | {t_exp} | {m_exp} |", flush=True)
                previous = (n, seconds, rss)


def best_of(fn, repeat: int, number: int = 1) -> tuple[float, object]:
    """Least time of ``repeat`` runs of ``number`` calls (seconds a call) and the last result."""
    best, out = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(number):
            out = fn()
        best = min(best, (time.perf_counter() - start) / number)
    return best, out


def best_alternating(fns: dict, repeat: int, number: int) -> tuple[dict, dict]:
    """:func:`best_of` of several functions, their runs interleaved (the same machine load)."""
    times = dict.fromkeys(fns, float("inf"))
    outs = {}
    for _ in range(repeat):
        for name, fn in fns.items():
            t, outs[name] = best_of(fn, 1, number)
            times[name] = min(times[name], t)
    return times, outs


def _windowed(cost: np.ndarray, band: int | None):
    from explorer.align.dtw import window

    win = window(cost.shape[0], cost.shape[1], band)
    if band is None:
        return cost[None], win.lo
    cols = win.lo[:, None] + np.arange(win.width)
    return np.where(win.valid, np.take_along_axis(cost, cols, axis=1), np.inf)[None], win.lo


def _ms(seconds: float, digits: int = 2) -> str:
    """Milliseconds with ``digits`` decimals, 3 significant digits under 1 ms; ``-`` for nan."""
    if math.isnan(seconds):
        return "-"
    ms = seconds * 1e3
    return f"{ms:.3g}" if ms < 1 else f"{ms:.{digits}f}"


def _dp_functions(cost: np.ndarray, table: np.ndarray, lo: np.ndarray, k: int | None) -> dict:
    """The DP of each implementation on one case: every function returns (paths, totals)
    (numpy, numba) or (total, path) (the plain recursions, on the dense matrix: the same array
    as the kernel's table when its window is the whole adult axis, cells outside a band at inf;
    not run for a narrower window)."""
    from explorer.align import dp_numpy
    from explorer.align.dtw import numba_available

    n = cost.shape[1]
    dense = table[0] if table.shape[2] == n else None  # the band as inf costs, or not expressed
    if k is None:
        fns = {"numpy": lambda: dp_numpy.dp_free(table, lo, n, True)}
    else:
        fns = {"numpy": lambda: dp_numpy.dp_limited(table, lo, n, True, k)}
    if not numba_available():
        return fns
    from benchmarks import plain_dtw
    from explorer.align import dp_numba

    if k is None:
        fns["numba"] = lambda: dp_numba.dp_free(table, lo, n, True)
        if dense is not None:
            fns["plain"] = lambda: plain_dtw.plain_free(dense, True)
            fns["rows"] = lambda: plain_dtw.plain_free_rows(dense, True)
    else:
        fns["numba"] = lambda: dp_numba.dp_limited(table, lo, n, True, k)
        if dense is not None:
            fns["plain"] = lambda: plain_dtw.plain_limited(dense, True, k)
    return fns


def bench_dtw() -> None:
    """The DP alone: the compiled kernel (``dp_numba.dp_free`` / ``dp_limited`` on the
    prepared table), the plain recursion of :mod:`benchmarks.plain_dtw` on the dense matrix
    (the same array for the free rules), numpy and dtw-python."""
    from explorer.align.dtw import frame_costs, numba_available

    try:
        import dtw as dtw_python
    except ImportError:
        dtw_python = None
    compiled = numba_available()
    if compiled:
        from benchmarks import plain_dtw
        from explorer.align import dp_numba

        # load (or on the first run ever compile) every compiled function
        for deletions in (True, False):
            dp_numba.dp_free(np.ones((1, 4, 4)), np.zeros(4, dtype=np.intp), 4, deletions)
            dp_numba.dp_limited(np.ones((1, 4, 4)), np.zeros(4, dtype=np.intp), 4, deletions, 1)
            plain_dtw.plain_free(np.ones((4, 4)), deletions)
            plain_dtw.plain_free_rows(np.ones((4, 4)), deletions)
            plain_dtw.plain_limited(np.ones((4, 4)), deletions, 1)
    report(
        "\n### DTW dynamic program alone (steps 0/1/2, one cost per child frame), ms, best of 7 "
        "(numpy and dtw-python: of 3, once at 5,000 frames)\n"
    )
    report(
        "| frames (adult x child) | rules | compiled (numba) | plain numba recursion | compiled / plain "
        "| plain, two rows | numpy | dtw-python asymmetric | agree |"
    )
    report("|---|---|---|---|---|---|---|---|---|")
    rng = np.random.default_rng(0)
    cases = (("free", None, None), ("max_repeats=3", None, 3), ("band=100", 100, None))
    for n in (150, 1_500, 5_000):
        cost = frame_costs(rng.normal(size=(n, 3)), rng.normal(size=(n + n // 20, 3)))
        repeat = 3 if n < 5_000 else 1
        for label, band, k in cases:
            table, lo = _windowed(cost, band)
            fns = _dp_functions(cost, table, lo, k)
            t_np, (ref_path, ref_cost) = best_of(fns.pop("numpy"), repeat)
            agree = []
            t_nb = t_plain = t_rows = float("nan")
            if compiled:
                times, outs = best_alternating(fns, 7, max(1, 1_000_000 // cost.size))
                t_nb = times["numba"]
                path, total = outs["numba"]
                same = np.array_equal(path, ref_path) and np.array_equal(total, ref_cost)
                agree.append("numba" if same else "numba NO")
                for name in ("plain", "rows"):
                    if name in outs:
                        total, path = outs[name]
                        same = np.array_equal(path, ref_path[0]) and total == ref_cost[0]
                        agree.append(name if same else f"{name} NO")
                t_plain, t_rows = times.get("plain", float("nan")), times.get("rows", float("nan"))
            t_py = float("nan")
            if dtw_python is not None and band is None and k is None:
                pattern = dtw_python.asymmetric
                t_py, other = best_of(
                    lambda c=cost, p=pattern: dtw_python.dtw(c, step_pattern=p, keep_internals=False), repeat
                )
                path = np.zeros(cost.shape[0], dtype=int)
                path[other.index1] = other.index2
                close = abs(other.distance - ref_cost[0]) <= 1e-9 * ref_cost[0]
                same = np.array_equal(path, ref_path[0]) and close
                agree.append("dtw-python" if same else "dtw-python NO")
            ratio = "-" if math.isnan(t_plain) else f"{t_nb / t_plain:.2f}"
            report(
                f"| {n:,} x {cost.shape[0]:,} | {label} | {_ms(t_nb)} | {_ms(t_plain)} | {ratio} "
                f"| {_ms(t_rows)} | {_ms(t_np, 1)} | {_ms(t_py, 1)} | {', '.join(agree) or '-'} |",
                flush=True,
            )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1_000, 10_000, 50_000])
    parser.add_argument("--warps", nargs="+", default=["shared", "per-joint"])
    parser.add_argument("--no-api", action="store_true", help="skip the align_motions table")
    parser.add_argument("--cli", action="store_true", help="also time `explorer align` on BVH files")
    parser.add_argument("--fit", action="store_true", help="with --cli, also `explorer fit`")
    parser.add_argument("--no-dtw", action="store_true", help="skip the DTW table")
    add_write_docs(parser)
    args = parser.parse_args(argv)
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    if not (DATA / PAIR[0]).is_file():
        report(f"Xia jump pair not found under {DATA}: alignment tables skipped")
    else:
        if not args.no_api:
            bench_alignment(args.sizes, args.warps, env)
        if args.cli:
            bench_cli(args.sizes, env, args.fit)
    if not args.no_dtw:
        bench_dtw()
    write_docs(args.write_docs, report.text(), None if argv is None else [__file__, *argv])
    return 0


if __name__ == "__main__":
    sys.exit(main())
