"""What the fitted models add to statistics mapping on the real pairs: dynamics, measured.

    nice -n 10 python benchmarks/child_dynamics.py [--shared ../shared/data] [--only SUBSTRING]

For each same-action case of the benchmark (``bench_quality.py``'s poster protocol, the child
styles only: Xia neutral -> childlike walk, Bandai normal -> childish walks and wave), and for
the only real jump (Xia neutral -> childlike, fitted on itself: too short to split), a
:class:`~explorer.style.translator.Translator` and statistics mapping are fitted on the training
part and translate the held-out adult. Both outputs are aligned to the held-out child by the
evaluation's time warp (:func:`explorer.align.pose_error.pose_error`) and compared, per body
part (legs, arms, trunk and head), in local joint positions over the child's height:

- ``err x sm``: the model's error over statistics mapping's;
- ``lag sm`` / ``lag model``: the lag (ms, positive: the child later) of the child's joint
  positions (0.5-8 Hz band) behind the aligned output's that maximizes their correlation.
  The evaluation's time warp is one warp for the whole body, so what is left is one part
  early or late against another;
- ``2nd gain``, ``delay``, ``fn``, ``zeta``: the share of statistics mapping's residual (after
  a per-channel least-squares gain and offset, which a static map could still fit) that a
  delayed second-order filter of its aligned output removes, and that filter's delay (ms),
  natural frequency (Hz) and damping ratio, one filter per body part chosen on a grid;
- ``acc c/sm``, ``acc m/sm``: RMS joint acceleration of the child and of the model over that
  of statistics mapping, each in its own time (secondary motion); on the ``hip y`` row, the
  RMS of the hip height's 1.5-8 Hz band instead (bounce).

The last lines give, per case, the arms' lag minus the legs' (``lag sm``), leaving out cases
where either hits the search bound, and its median: how far ahead of its legs a child's arms
move, compared with its adult's. The figures are what ``explorer/samples`` plants into the
procedural child (:data:`explorer.samples.jump.CHILD_STYLE` and ``data_samples/README.md``
quote them).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

import numpy as np
from scipy.signal import bilinear, butter, lfilter, sosfiltfilt

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from explorer.align.pose_error import child_poses, pose_error  # noqa: E402
from explorer.evaluate.baselines import StatsMapBaseline  # noqa: E402
from explorer.evaluate.datasets import poster_cases, xia_pairs  # noqa: E402
from explorer.evaluate.protocols import Case  # noqa: E402
from explorer.motion.local import to_local  # noqa: E402
from explorer.style.translator import Translator  # noqa: E402

PARTS = {
    "legs": ("leg", "foot", "toe", "knee", "thigh", "ankle", "hip"),
    "arms": ("arm", "hand", "shoulder", "elbow", "wrist", "finger", "thumb", "clavicle"),
}
MAX_LAG = 0.25  # seconds searched either side


def part_of(name: str) -> str:
    """``legs``, ``arms`` or ``trunk`` (spine, neck, head) by the joint's name."""
    low = name.lower()
    for part, words in PARTS.items():
        if any(w in low for w in words):
            return part
    return "trunk"


def band(x: np.ndarray, fps: float, low: float, high: float) -> np.ndarray:
    """Zero-phase band-pass of ``x`` (T, ...) along time."""
    sos = butter(2, [low, min(high, 0.45 * fps)], btype="band", fs=fps, output="sos")
    return sosfiltfilt(sos, x, axis=0)


def best_lag(child: np.ndarray, output: np.ndarray, fps: float) -> float:
    """Lag (s) of ``child`` (T, N) behind ``output`` (T, N) that maximizes the correlation of
    their 0.5-8 Hz bands, refined between frames by a parabola through the peak."""
    a, b = band(child, fps, 0.5, 8.0), band(output, fps, 0.5, 8.0)
    n = int(round(MAX_LAG * fps))
    lags = np.arange(-n, n + 1)
    scores = []
    for d in lags:
        x, y = (a[d:], b[: len(b) - d]) if d >= 0 else (a[: len(a) + d], b[-d:])
        scores.append(np.sum(x * y) / max(np.sqrt(np.sum(x * x) * np.sum(y * y)), 1e-12))
    k = int(np.argmax(scores))
    shift = 0.0
    if 0 < k < len(lags) - 1:
        left, mid, right = scores[k - 1], scores[k], scores[k + 1]
        shift = 0.5 * (left - right) / min(left - 2 * mid + right, -1e-12)
    return float((lags[k] + shift) / fps)


def second_order_filter(u: np.ndarray, fps: float, delay: int, fn: float, zeta: float) -> np.ndarray:
    """``u`` (T, N) delayed by ``delay`` frames and through a unit-gain second-order low-pass
    of natural frequency ``fn`` (Hz) and damping ratio ``zeta`` (bilinear transform, starting
    at rest on the first frame)."""
    w = 2 * np.pi * fn
    b, a = bilinear([w * w], [1.0, 2 * zeta * w, w * w], fs=fps)
    src = np.concatenate([np.repeat(u[:1], delay, axis=0), u[: len(u) - delay]]) if delay else u
    return src[0] + lfilter(b, a, src - src[0], axis=0)


FREQS = (1.0, 1.5, 2.0, 3.0, 4.0, 6.0)
ZETAS = (0.2, 0.35, 0.5, 0.7, 1.0)
DELAYS = (0.0, 0.033, 0.067, 0.1, 0.15)


def static_fit(y: np.ndarray, u: np.ndarray) -> float:
    """Squared residual of the per-channel least squares ``y = a + b u`` (T, N each)."""
    uc, yc = u - u.mean(axis=0), y - y.mean(axis=0)
    b = np.sum(uc * yc, axis=0) / np.maximum(np.sum(uc * uc, axis=0), 1e-12)
    return float(np.sum((yc - b * uc) ** 2))


def second_order(child: np.ndarray, output: np.ndarray, fps: float) -> tuple[float, float, float, float]:
    """How far a lagged second-order filter of the aligned output (T, N) goes beyond a static
    per-channel map towards the child (T, N): (share of the static map's squared residual it
    removes, its delay in s, natural frequency in Hz, damping ratio), one filter for the
    part, chosen on a grid; the per-channel gain and offset are least squares either way."""
    static = static_fit(child, output)
    best = (static, 0.0, float("nan"), float("nan"))
    for delay in DELAYS:
        for fn in FREQS:
            for zeta in ZETAS:
                rest = static_fit(child, second_order_filter(output, fps, int(round(delay * fps)), fn, zeta))
                if rest < best[0]:
                    best = (rest, delay, fn, zeta)
    return (1.0 - best[0] / static if static > 0 else float("nan"), *best[1:])


def rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x**2)))


def accel(x: np.ndarray, fps: float) -> float:
    return rms(np.diff(x, 2, axis=0) * fps**2)


def measure(case) -> list[dict]:
    """Per body part figures of one case (see the module docstring)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = Translator().fit(list(case.train)).translate(case.adult).motion
    statsmap = StatsMapBaseline().fit(list(case.train)).translate(case.adult)
    ref = child_poses(case.child)
    fps = case.child.fps
    scored = {"sm": pose_error(statsmap, ref), "model": pose_error(model, ref)}
    child = ref.joints  # (T', K, 3) over the height
    own = {"c": child, **{k: s.joints / ref.height for k, s in scored.items()}}  # each in its own time
    aligned = {k: s.joints[s.path] / ref.height for k, s in scored.items()}
    parts = np.array([part_of(n) for n in ref.names])
    rows = []
    for part in ("legs", "arms", "trunk"):
        cols = parts == part
        if not cols.any():
            continue
        c = child[:, cols].reshape(len(child), -1)
        sm, mo = (aligned[k][:, cols].reshape(len(child), -1) for k in ("sm", "model"))
        err = {k: np.linalg.norm(aligned[k][:, cols] - child[:, cols], axis=2).mean() for k in aligned}
        acc = {k: accel(v[:, cols], fps) for k, v in own.items()}
        share, delay, fn, zeta = second_order(c, sm, fps)
        rows.append(
            {
                "case": case.name, "part": part, "err x sm": err["model"] / err["sm"],
                "lag sm": 1000 * best_lag(c, sm, fps), "lag model": 1000 * best_lag(c, mo, fps),
                "2nd gain": share, "delay": 1000 * delay, "fn": fn, "zeta": zeta,
                "acc c/sm": acc["c"] / acc["sm"], "acc m/sm": acc["model"] / acc["sm"],
            }
        )  # fmt: skip
    hip = {"c": to_local(case.child).root[:, 0], **{k: s.local.root[:, 0] for k, s in scored.items()}}
    hip = {k: v / ref.height for k, v in hip.items()}
    bounce = {k: rms(band(v, fps, 1.5, 8.0)) for k, v in hip.items()}
    sm, mo = (hip[k][scored[k].path, None] for k in ("sm", "model"))
    share, delay, fn, zeta = second_order(hip["c"][:, None], sm, fps)
    rows.append(
        {
            "case": case.name, "part": "hip y", "lag sm": 1000 * best_lag(hip["c"][:, None], sm, fps),
            "lag model": 1000 * best_lag(hip["c"][:, None], mo, fps),
            "2nd gain": share, "delay": 1000 * delay, "fn": fn, "zeta": zeta,
            "acc c/sm": bounce["c"] / bounce["sm"], "acc m/sm": bounce["model"] / bounce["sm"],
        }
    )  # fmt: skip
    return rows


COLUMNS = ("err x sm", "lag sm", "lag model", "2nd gain", "delay", "fn", "zeta", "acc c/sm", "acc m/sm")


def table(rows: list[dict]) -> str:
    """The rows as a fixed-width table, one line per case and body part."""
    head = f"{'case':34s} {'part':5s} " + " ".join(f"{c:>11s}" for c in COLUMNS)
    lines = [head]
    for r in rows:
        cells = " ".join(f"{r[c]:11.2f}" if c in r and np.isfinite(r[c]) else f"{'-':>11s}" for c in COLUMNS)
        lines.append(f"{r['case'][:34]:34s} {r['part']:5s} {cells}")
    return "\n".join(lines)


def summary(rows: list[dict]) -> str:
    """Medians over the cases, per body part."""
    lines = ["", "median over the cases:"]
    for part in ("legs", "arms", "trunk", "hip y"):
        mine = [r for r in rows if r["part"] == part]
        cells = []
        for c in COLUMNS:
            values = [r[c] for r in mine if c in r and np.isfinite(r[c])]
            cells.append(f"{np.median(values):11.2f}" if values else f"{'-':>11s}")
        lines.append(f"{'':34s} {part:5s} " + " ".join(cells))
    lead = arm_lead(rows)
    lines += ["", "arms' lag minus legs' (ms, statistics mapping), cases off the search bound:"]
    lines += [f"  {case:34s} {value:8.1f}" for case, value in lead.items()]
    if lead:
        lines.append(f"  {'median':34s} {np.median(list(lead.values())):8.1f}")
    return "\n".join(lines)


def arm_lead(rows: list[dict]) -> dict[str, float]:
    """Per case, the arms' ``lag sm`` minus the legs' (ms), where neither is within a frame
    of the +-``MAX_LAG`` search bound."""
    bound = 1000 * MAX_LAG - 20.0
    out = {}
    for case in dict.fromkeys(r["case"] for r in rows):
        lag = {r["part"]: r["lag sm"] for r in rows if r["case"] == case}
        if "arms" in lag and "legs" in lag and max(abs(lag["arms"]), abs(lag["legs"])) < bound:
            out[case] = lag["arms"] - lag["legs"]
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--shared", type=Path, default=ROOT.parent / "shared" / "data")
    parser.add_argument("--only", default="", help="cases whose name contains this")
    args = parser.parse_args(argv)
    if not (args.shared / "xia").is_dir():
        print(f"{args.shared}: no shared data", file=sys.stderr)
        return 1
    jump = xia_pairs(args.shared)["jump"]
    cases = [c for c in poster_cases(args.shared) if "old" not in c.name]
    cases.append(Case("xia-childlike jump (fitted on itself)", (jump,), *jump))
    cases = [c for c in cases if args.only in c.name]
    rows = []
    for case in cases:
        measured = measure(case)
        rows += measured
        print(table(measured).split("\n", 1)[1], flush=True)
    print()
    print(table(rows))
    print(summary(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
