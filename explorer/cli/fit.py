"""``explorer fit --pair ADULT CHILD ... -o MODEL``: learn a translator from aligned pairs."""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

from explorer.align.settings import WARP_MODES
from explorer.cli.band import add_band
from explorer.cli.fit_pairs import add_many_pairs_arguments
from explorer.cli.options import BLOCK_ROWS, ORDER, REPEAT, RIDGE, SECONDS, WEIGHT, add_max_gap
from explorer.formats.output_paths import check_outputs
from explorer.limits import FPS
from explorer.style.settings import TIMING_MODES

if TYPE_CHECKING:
    from explorer.style.translator import Translator


def add_parser(subparsers) -> None:
    """Register the subcommand."""
    p = subparsers.add_parser(
        "fit",
        help="learn an adult -> child translator from pairs",
        description="Align every pair (iterative motion warping), identify the per-joint state-space "
        "models, and save the translator as one .npz file.",
    )
    p.add_argument(
        "--pair", nargs=2, action="append", type=Path, default=[], metavar=("ADULT", "CHILD"),
        help="a training pair, adult then child (.bvh or Kinect .csv); repeatable",
    )  # fmt: skip
    add_many_pairs_arguments(p)
    p.add_argument("-o", "--output", type=Path, required=True, metavar="MODEL", help="model file (.npz)")
    p.add_argument("--order", type=ORDER, help="model order (default: chosen from the data per joint)")
    p.add_argument("--max-order", type=ORDER, default=8, help="cap of the data-chosen order (default 8)")
    p.add_argument("--repeat", type=REPEAT, default=1, help="tile each pair K times (the poster used 28)")
    p.add_argument("--block-rows", type=BLOCK_ROWS, help="Hankel block rows (default: from the order)")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--per-joint", dest="mode", action="store_const", const="per-joint", help="default")
    group.add_argument("--whole-body", dest="mode", action="store_const", const="whole-body")
    p.add_argument(
        "--poster", action="store_true", help="the poster's setting: order 40, repeat 28, child time"
    )
    p.add_argument("--warp", choices=WARP_MODES, default="shared", help="time warp of the alignment")
    p.add_argument("--ridge", type=RIDGE, default=0.1, help="shrinkage toward statistics mapping")
    p.add_argument("--max-time-constant", type=SECONDS, default=0.2, help="slowest pole, seconds")
    p.add_argument("--timing", choices=TIMING_MODES, default="constant", help="default timing of translate")
    p.add_argument("--no-guard", action="store_true", help="no validation fallback on unfamiliar input")
    p.add_argument("--no-foot-cleanup", action="store_true", help="do not keep the input's foot contacts")
    p.add_argument("--no-feedthrough", action="store_true", help="keep D = 0")
    p.add_argument("--no-residual", action="store_true", help="learn y itself instead of y - u")
    p.add_argument("-F", "--scale-smoothness", type=WEIGHT, help="alignment smoothness of the scale")
    p.add_argument("-G", "--offset-smoothness", type=WEIGHT, help="alignment smoothness of the offset")
    p.add_argument("--no-deletions", action="store_true", help="alignment without deletions")
    add_band(p)
    p.add_argument("--fps", type=FPS, default=30.0, help="rate Kinect CSVs are resampled to")
    p.add_argument(
        "--joint-map", type=Path, metavar="FILE",
        help="JSON/TOML joint map of the pairs' rig (the pairs are then fitted on the canonical body)",
    )  # fmt: skip
    p.add_argument("--quiet", action="store_true", help="no progress bar, no model warnings")
    add_max_gap(p)
    p.set_defaults(run=run, mode=None)


def translator_from_args(args: argparse.Namespace, fps: float) -> Translator:
    """The Translator the options describe."""
    from explorer.align.imw import WarpParams
    from explorer.cli.align import params_from_args
    from explorer.style.translator import Translator

    band = getattr(args, "band", "auto")
    custom_warp = (
        args.scale_smoothness is not None or args.offset_smoothness is not None or args.no_deletions
    ) or band != "auto"
    warp_params = None
    if custom_warp:
        defaults = argparse.Namespace(
            scale_smoothness=args.scale_smoothness, offset_smoothness=args.offset_smoothness,
            no_deletions=args.no_deletions, max_repeats=None, band=band, max_iter=WarpParams().max_iter,
            tol=WarpParams().tol,
        )  # fmt: skip
        warp_params = params_from_args(defaults, fps)
    settings = dict(
        order=args.order, block_rows=args.block_rows, mode=args.mode or "per-joint", repeat=args.repeat,
        feedthrough=not args.no_feedthrough, warp=args.warp, warp_params=warp_params, timing=args.timing,
        max_order=args.max_order, residual=not args.no_residual, progress=None if not args.quiet else False,
        ridge=args.ridge, max_time_constant=args.max_time_constant,
        guard=not getattr(args, "no_guard", False), foot_cleanup=not getattr(args, "no_foot_cleanup", False),
    )  # fmt: skip
    if args.poster:
        overrides = {k: v for k, v in settings.items() if k in ("warp_params", "progress")}
        if args.order is not None:
            overrides["order"] = args.order
        return Translator.poster(**overrides)
    return Translator(**settings)


def run(args: argparse.Namespace) -> int:
    """Fit and save."""
    from explorer.batch.executors import make_executor
    from explorer.cli.fit_pairs import load_pairs, pair_paths
    from explorer.rig.translate import fit_on_rigs

    paths = pair_paths(args)
    check_outputs([args.output], [path for pair in paths for path in pair] + [args.joint_map])
    pairs = load_pairs(paths, args.fps, args.max_gap)
    if args.joint_map is not None:
        from explorer.rig.translate import canonical_pairs  # issue 12

        pairs = canonical_pairs(pairs, args.joint_map)
    translator = translator_from_args(args, pairs[0][0].fps)
    start = time.perf_counter()
    with (
        warnings.catch_warnings(record=True) as caught,
        make_executor(args.workers, args.scheduler) as executor,
    ):
        warnings.simplefilter("always")
        warnings.simplefilter("error", RuntimeWarning)  # numerical trouble is an error, not a note
        fit_on_rigs(translator, pairs, mapper=executor.map)
    seconds = time.perf_counter() - start
    translator.save(args.output)
    orders = sorted({m.order for m in translator.models_})
    print(
        f"fitted {len(translator.models_)} models ({translator.mode}, orders {', '.join(map(str, orders))}) "
        f"on {len(pairs)} pair(s) in {seconds:.2f} s; wrote {args.output}"
    )
    guard = getattr(translator, "guard_", None)
    if guard is not None and guard.rate_errors:
        errors = ", ".join(f"{k} {v:.3f}" for k, v in guard.rate_errors.items())
        rate = f"{translator.rate_:.3f} ({translator.rate_rule_})"
        print(f"timing: constant rate {rate}; left-out timing error {errors}")
    if guard is not None:
        smoothing = f"{guard.smoothing:.3f} s" if guard.smoothing > 0 else "none"
        print(f"output smoothing: {smoothing} (the training translations no jerkier than their children)")
    notes = sorted({str(w.message).split(";")[0] for w in caught})
    if notes and not args.quiet:
        print(f"{len(caught)} note(s) from the identification, for example: {notes[0]}")
    return 0
