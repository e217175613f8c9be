"""Benchmark of the subspace identification (prints a table).

Cases
-----
* ``xia poster``: the real Xia jump pair (neutral_16_000 -> childlike_16_000), root-relative
  LeftHand positions, both resampled to 152 frames and normalized, repeated 28 times
  (4,256 samples), order 40 (the poster's setting).
* ``xia default``: the same pair, not repeated, order chosen by the documented rule.
* ``known-40 4k``: a known order-40, 3-in/3-out system, 4,256 samples, 5 % output noise.
* ``kinect pair``: the known system, 150 frames (a Kinect jump at 30 Hz) repeated 28 times.
* ``known-40 42k``: the known system, 42,000 samples.

Fit: NRMSE fit (mean over outputs). For the xia rows it is measured on the unrepeated pair
with each model's least-squares initial state; for the known system on fresh validation data
from a zero state. When ``octave`` with the control package is installed, the same data go
through a temporary file to Octave's ``n4sid`` and ``moesp`` (SLICOT IB01AD/IB01BD, each
with its own default horizon ``s = min(2 n, n + 10)``), timed with tic/toc inside Octave.
``n4sid`` also solves a Riccati equation for the Kalman gain, which fails on the repeated
(near-deterministic) rows; ``moesp`` (the same algorithm family as explorer's PO-MOESP)
runs on all of them. Times are the best of 3 runs on both sides; both use OpenBLAS, so on a
shared machine both suffer the same contention; ``OPENBLAS_NUM_THREADS=1 python
benchmarks/bench_subspace.py`` pins both to one thread (steadier under load). Run:
``python benchmarks/bench_subspace.py``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from explorer.style.statespace import StateSpace
from explorer.style.subspace import estimate_initial_state, identify, nrmse_fit

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "xia"
OCTAVE_METHODS = ("n4sid", "moesp")


def random_system(n: int, m: int, p: int, seed: int = 0) -> StateSpace:
    """A stable random order-n system with poles of radius 0.5 to 0.95."""
    rng = np.random.default_rng(seed)
    A = np.zeros((n, n))
    for i in range(0, n - 1, 2):
        r, th = rng.uniform(0.5, 0.95), rng.uniform(0.1, np.pi - 0.1)
        A[i : i + 2, i : i + 2] = r * np.array([[np.cos(th), np.sin(th)], [-np.sin(th), np.cos(th)]])
    if n % 2:
        A[-1, -1] = 0.8
    V = rng.standard_normal((n, n))
    return StateSpace(
        V @ A @ np.linalg.inv(V),
        rng.standard_normal((n, m)),
        rng.standard_normal((p, n)),
        rng.standard_normal((p, m)),
    )


def xia_pair(frames: int = 152) -> tuple[np.ndarray, np.ndarray] | None:
    """Root-relative LeftHand of the Xia jump pair, resampled to ``frames`` and normalized."""
    from explorer.formats.bvh import read_bvh

    paths = DATA / "neutral_16_000.bvh", DATA / "childlike_16_000.bvh"
    if not all(p.is_file() for p in paths):
        return None
    out = []
    for path in paths:
        motion = read_bvh(path).to_motion()
        j = motion.skeleton.index("LeftHand")
        rel = motion.positions[:, j] - motion.positions[:, 0]
        grid = np.linspace(0, len(rel) - 1, frames)
        res = np.stack([np.interp(grid, np.arange(len(rel)), rel[:, c]) for c in range(3)], axis=1)
        out.append((res - res.mean(axis=0)) / res.std(axis=0))
    return out[0], out[1]


def octave_ident(
    u: np.ndarray, y: np.ndarray, order: int | None, method: str = "n4sid", repeats: int = 1
) -> tuple[float, StateSpace] | str:
    """Octave ``n4sid`` or ``moesp`` on (u, y): (best seconds inside Octave, model), or why it failed.

    Both call SLICOT IB01AD (R factor, singular values) and IB01BD (A, C, B, D and the
    Kalman gain, whose Riccati equation fails on repeated, near-deterministic data for
    ``n4sid``; ``moesp`` reports "deterministic" and sets the gain to zero instead).
    """
    if shutil.which("octave-cli") is None:
        return "octave not installed"
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "data.txt"
        np.savetxt(data, np.hstack([u, y]))
        m = u.shape[1]
        order_arg = f", {order}" if order is not None else ""
        script = (
            f"pkg load control; d = load('{data}'); dat = iddata(d(:, {m + 1}:end), d(:, 1:{m}), 1);"
            f"t = inf; for i = 1:{repeats}; tic; sys = {method}(dat{order_arg}); t = min(t, toc); end;"
            f"[a, b, c, dd] = ssdata(sys); save('-ascii', '{tmp}/t.txt', 't');"
            f"save('-ascii', '{tmp}/a.txt', 'a'); save('-ascii', '{tmp}/b.txt', 'b');"
            f"save('-ascii', '{tmp}/c.txt', 'c'); save('-ascii', '{tmp}/d.txt', 'dd');"
        )
        run = subprocess.run(
            ["octave-cli", "-q", "--eval", script], capture_output=True, text=True, timeout=600
        )
        if run.returncode != 0:
            errors = [ln for ln in run.stderr.splitlines() if ln.startswith("error:")]
            if not errors:
                return "failed (see octave)"
            if "'nuser' invalid" in errors[0]:
                return "failed: order >= Octave's s"
            if "IB01BD: 7" in errors[0]:
                return "failed: IB01BD Riccati (Kalman gain)"
            return "failed: " + errors[0].removeprefix("error: ").removeprefix("ident: ")[:36]
        load = lambda name: np.atleast_2d(np.loadtxt(Path(tmp) / f"{name}.txt"))  # noqa: E731
        n = load("a").shape[0]
        B = load("b").reshape(n, m)
        C = load("c").reshape(-1, n)
        return float(load("t")[0, 0]), StateSpace(load("a"), B, C, load("d").reshape(C.shape[0], m))


def timed(fn, repeats: int = 3):
    """Best wall time of ``repeats`` calls and the last result."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def main() -> None:
    """Run every case and print the table."""
    rows = []
    true = random_system(40, 3, 3)
    rng = np.random.default_rng(1)
    u_val = rng.standard_normal((2000, 3))
    y_val = true.simulate(u_val)

    def known_fit(sys: StateSpace) -> float:
        return float(nrmse_fit(y_val, sys.simulate(u_val)).mean())

    cases = []
    pair = xia_pair()
    if pair is not None:
        u, y = pair

        def xia_fit(sys: StateSpace, u=u, y=y) -> float:
            return float(nrmse_fit(y, sys.simulate(u, estimate_initial_state(sys, u, y))).mean())

        cases.append(("xia poster (152x28)", np.tile(u, (28, 1)), np.tile(y, (28, 1)), 40, xia_fit))
        cases.append(("xia default (152)", u, y, None, xia_fit))
    for name, T, repeat in (
        ("known-40 4k", 4256, 1),
        ("kinect pair (150x28)", 150, 28),
        ("known-40 42k", 42000, 1),
    ):
        u = rng.standard_normal((T, 3))
        y = true.simulate(u)
        y = y + 0.05 * y.std(axis=0) * rng.standard_normal(y.shape)
        cases.append((name, np.tile(u, (repeat, 1)), np.tile(y, (repeat, 1)), 40, known_fit))

    for name, u, y, order, fit in cases:
        repeats = 3
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            seconds, est = timed(lambda u=u, y=y, order=order: identify([(u, y)], order=order), repeats)
        row = [name, len(u), est.order, f"{seconds:.3f}", f"{fit(est.system):.4f}", len(est.reflected_poles)]
        for method in OCTAVE_METHODS:
            octave = octave_ident(u, y, order if order is not None else est.order, method, repeats)
            if isinstance(octave, str):
                row += [octave, ""]
            else:
                row += [f"{octave[0]:.3f}", f"{fit(octave[1]):.4f}"]
        rows.append(tuple(row))

    header = ("case", "samples", "order", "explorer s", "explorer fit", "reflected")
    for method in OCTAVE_METHODS:
        header += (f"{method} s", f"{method} fit")
    widths = [max(len(str(r[i])) for r in [*rows, header]) for i in range(len(header))]
    line = lambda r: "  ".join(str(v).rjust(w) for v, w in zip(r, widths))  # noqa: E731
    print(line(header))
    print("  ".join("-" * w for w in widths))
    for r in rows:
        print(line(r))
    threads = os.environ.get("OPENBLAS_NUM_THREADS", "default")
    print(f"OPENBLAS_NUM_THREADS={threads} (both sides), load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
