"""Latency of the explorer: from a change to an updated scene and plots (prints a table).

Runs the off-screen window on the data_samples jump pair (60 fps, 142 / 169 frames,
input adult2_jump), shown once so that every ``render()`` really renders (before
``show`` PyVista skips it), and times, median over repeats:

- a frame change through the slider (scene, plot markers blitted, render);
- the one-joint alignment alone (the floor of the next two rows);
- a change of F, and of G, on the selected joint's alignment view, as the window
  shows it first (``show_alignment_view``: one joint warped from the session's
  prepared pair, the alignment plots updated in place and blitted over kept
  ticks, the plots' side rendered); goal 100 ms;
- a change of F for all joints (the view above, then the full alignment,
  identification, translation, every plot, render);
- a change of the order through the slider (models re-estimated from the kept
  factorizations, translation, plots, render), total and per joint model; goal
  under 300 ms per joint.

``--threads N`` limits the BLAS threads (set before numpy is imported): on a
loaded two-core machine the multi-threaded QR of the identification can be ten
times slower than a single thread.

Usage: ``python benchmarks/bench_latency.py [--repeats N] [--threads N]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

SAMPLES = Path(__file__).resolve().parents[1] / "data_samples"


def timed(action, repeats: int) -> float:
    times = []
    for k in range(repeats):
        start = time.perf_counter()
        action(k)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--threads", type=int, default=None, help="BLAS threads (default: the library's)")
    args = parser.parse_args()
    if args.threads is not None:
        for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
            os.environ[name] = str(args.threads)

    from explorer.session import Session
    from explorer.view.window import ExplorerWindow

    session = Session.from_files(
        SAMPLES / "adult_jump.bvh", SAMPLES / "child_jump.bvh", SAMPLES / "adult2_jump.bvh"
    )
    window = ExplorerWindow(session, off_screen=True, window_size=(1400, 760))
    window.plotter.show(auto_close=False)  # from now on render() renders
    n_models = len(session.translator.models_)
    rows = []

    def frame(k):
        window.set_slider("frame", 10 + 7 * k)

    rows.append(("frame change", timed(frame, args.repeats * 4), 0.100))

    window._stop()  # time the two halves of an F change separately

    def joint_only(k):
        session.update(scale_smoothness=120.0 + 5 * k)
        session.joint_alignment()

    rows.append(("one-joint alignment alone", timed(joint_only, args.repeats), None))

    def f_one_joint(k):
        session.update(scale_smoothness=150.0 + 25 * k)
        window.show_alignment_view()

    rows.append(("F, selected joint's view", timed(f_one_joint, args.repeats), 0.100))

    def g_one_joint(k):
        session.update(offset_smoothness=150.0 + 25 * k)
        window.show_alignment_view()

    rows.append(("G, selected joint's view", timed(g_one_joint, args.repeats), 0.100))

    def f_all(k):
        session.update(scale_smoothness=300.0 + 25 * k)
        window.show_alignment_view()
        window._show_results()
        window.render()

    rows.append(("F, all joints (+ fit, translation)", timed(f_all, max(2, args.repeats // 2)), None))
    window._stop = session.observe(window._on_change)

    def order(k):
        window.set_slider("order", 2 + k % 4)

    t_order = timed(order, args.repeats)
    rows.append(("order change (total)", t_order, None))
    rows.append((f"order change per joint model ({n_models})", t_order / n_models, 0.300))
    window.close()

    threads = "library default" if args.threads is None else str(args.threads)
    print(f"BLAS threads: {threads}; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"{'change':<42} {'median ms':>10} {'goal ms':>9}  ok")
    for name, seconds, goal in rows:
        goal_text = "-" if goal is None else f"{1000 * goal:.0f}"
        ok = "" if goal is None else ("yes" if seconds < goal else "NO")
        print(f"{name:<42} {1000 * seconds:>10.1f} {goal_text:>9}  {ok}")


if __name__ == "__main__":
    main()
