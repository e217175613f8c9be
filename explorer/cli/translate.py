"""``explorer translate MODEL INPUT -o OUT.bvh``: child-like motion from an adult one."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from explorer.cli.options import add_max_gap
from explorer.errors import FormatError
from explorer.formats.output_paths import check_outputs
from explorer.limits import FPS, real
from explorer.style.settings import TIMING_MODES

if TYPE_CHECKING:
    from explorer.formats.bvh import BvhData
    from explorer.motion.motion import Motion
    from explorer.style.translator import Translator


def add_parser(subparsers) -> None:
    """Register the subcommand."""
    p = subparsers.add_parser(
        "translate",
        help="translate an adult motion with a fitted model",
        description="Translate INPUT with MODEL and write the child-like motion as BVH (Euler angles, "
        "for Maya and Blender) or as a Kinect CSV.",
    )
    p.add_argument("model", type=Path, help="a model written by `explorer fit`")
    p.add_argument("input", type=Path, help="adult motion on the training skeleton (.bvh or .csv)")
    p.add_argument("-o", "--output", type=Path, required=True, help="OUT.bvh or OUT.csv (written atomically)")
    p.add_argument("--timing", choices=TIMING_MODES, help="timing (default: the model's)")
    p.add_argument("--reference", type=Path, metavar="CHILD", help="child motion for --timing reference")
    p.add_argument(
        "--skeleton", type=Path, metavar="TEMPLATE.bvh",
        help="BVH skeleton to write onto, or 'child' (the training child's rig); default: the input's "
        "own rig (bones scaled to the child's height) for an input on another rig, else the child's",
    )  # fmt: skip
    p.add_argument("--joint-map", type=Path, metavar="FILE", help="JSON/TOML joint map of the input's rig")
    p.add_argument("--no-foot-cleanup", action="store_true", help="do not keep the input's foot contacts")
    p.add_argument(
        "--cycles", type=real(0, 1000, low_open=True), metavar="N",
        help="INPUT is a single-cycle loop (its last pose repeats its first): play it for N cycles "
        "before translating (each repeat moved by the cycle's own travel and turn)",
    )  # fmt: skip
    p.add_argument("--fps", type=FPS, default=30.0, help="rate Kinect CSVs are resampled to")
    add_max_gap(p)
    p.set_defaults(run=run)


def translate_other_rig(
    translator: Translator, motion: Motion, reference, timing: str, args, template: BvhData | None = None
) -> str:
    """Issue 12: an input on another rig, through the canonical body, written on the chosen rig.

    ``template`` is the ``--skeleton`` BVH, already read (None for the input's or the
    child's rig)."""
    from explorer.body import map_skeleton
    from explorer.export.write import write_motion
    from explorer.motion.motion import Motion
    from explorer.rig.translate import translate_on_rig

    if args.output.suffix.lower() not in (".bvh", ".csv"):
        raise FormatError(args.output, f"unknown output format {args.output.suffix!r}: use .bvh or .csv")

    skeleton = "input" if args.skeleton is None else "child" if str(args.skeleton) == "child" else None
    if args.skeleton is None and args.output.suffix.lower() == ".csv":
        skeleton = "child"  # a Kinect CSV carries no rig: the model's output goes to Kinect joints
    if skeleton is None:
        from explorer.export.rig_retarget import template_rig
        from explorer.formats.bvh import read_bvh

        template = template if template is not None else read_bvh(args.skeleton)
        skeleton = template_rig(template, name=str(args.skeleton))
    mapping = map_skeleton(motion.skeleton, args.joint_map, name=str(args.input))
    out = translate_on_rig(
        translator, motion, timing=timing, reference=reference, skeleton=skeleton, mapping=mapping,
        foot_cleanup=False if args.no_foot_cleanup else None,
    )  # fmt: skip
    if args.output.suffix.lower() == ".csv":
        from explorer.body.kinect import to_kinect_joints
        from explorer.formats.kinect import write_kinect_csv

        kinect = to_kinect_joints(out if isinstance(out, Motion) else out.to_motion())
        write_kinect_csv(args.output, kinect)
        return f"wrote {args.output} ({kinect.n_frames} frames, Kinect CSV)"
    if isinstance(out, Motion):
        return write_motion(out, args.output)
    from explorer.formats.bvh import write_bvh

    write_bvh(args.output, out)
    return (
        f"wrote {args.output} ({out.n_frames} frames at {out.fps:g} fps, {out.skeleton.n_joints} joints, "
        f"{mapping.family} rig)"
    )


def translate_with_novelty(translator: Translator, motion: Motion, **options):
    """``translator.translate(motion, **options)`` (a Translation) and the input's novelty,
    which the caller prints (the translator's warning of an unfamiliar input is held back for
    that). The novelty is the one the translation assessed, computed anew only where the
    translation assessed none (the child-time reference path)."""
    import warnings

    from explorer.style.guard.novelty import NOVELTY_WARNING

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=f".*{NOVELTY_WARNING}")  # printed by the caller
        translation = translator.translate(motion, **options)
    novelty = translation.novelty
    return translation, novelty if novelty is not None else translator.novelty(motion)


def played_loop(motion: Motion, cycles: float, path: Path) -> Motion:
    """``motion``, a single-cycle loop, played for ``cycles`` cycles
    (:func:`explorer.motion.cycles.repeat_loop`); a :class:`FormatError` naming ``path``
    when it is not a loop or the result would exceed the frame limit."""
    from explorer.limits import MAX_FRAMES
    from explorer.motion.cycles import cycle, repeat_loop

    found = cycle(motion)
    if not found.loop or found.period is None:
        what = f"repeats every {found.period:.1f} frames" if found.period else "does not repeat"
        raise FormatError(
            path, f"--cycles needs a single-cycle loop (last pose = first pose); this clip {what}"
        )
    n_frames = int(round(cycles * found.period)) + 1
    if n_frames > MAX_FRAMES:
        raise FormatError(
            path, f"--cycles {cycles:g} would make {n_frames} frames (the limit is {MAX_FRAMES})"
        )
    print(f"played the {found.period:.0f}-frame loop for {cycles:g} cycles: {n_frames} frames")
    return repeat_loop(motion, n_frames)


def run(args: argparse.Namespace) -> int:
    """Translate and write."""
    from explorer.export.write import write_motion
    from explorer.formats.io import load_motion
    from explorer.style.translator import Translator

    template = None if args.skeleton is None or str(args.skeleton) == "child" else args.skeleton
    check_outputs([args.output], [args.model, args.input, args.reference, template, args.joint_map])
    translator = Translator.load(args.model)
    other_template = False
    template_data = None
    if template is not None and args.output.suffix.lower() == ".bvh":
        from explorer.formats.bvh import read_bvh
        from explorer.formats.kinect import is_kinect_skeleton

        template_data = read_bvh(template)  # read once, here (a CSV output reads it where it needs it)
        output_skeleton = translator.output_skeleton_
        other_template = not (
            template_data.skeleton.same_structure(output_skeleton) or is_kinect_skeleton(output_skeleton)
        )  # a template on another rig: through the canonical body (issue 12)
    motion = load_motion(args.input, fps=args.fps, max_gap=args.max_gap)
    if args.cycles is not None:
        motion = played_loop(motion, args.cycles, args.input)
    reference = (
        load_motion(args.reference, fps=args.fps, max_gap=args.max_gap)
        if args.reference is not None
        else None
    )
    timing = args.timing or translator.timing
    if timing == "reference" and reference is None:
        raise FormatError(args.input, "--timing reference needs --reference CHILD")
    if reference is not None and not reference.skeleton.same_structure(translator.skeleton_):
        from explorer.rig.translate import on_training_rig  # issue 12: a reference child on another rig

        reference = on_training_rig(translator, reference)
    on_training_rig_ = motion.skeleton.same_structure(translator.skeleton_)
    if not on_training_rig_ or args.joint_map is not None or other_template:
        import warnings

        from explorer.style.guard.novelty import NOVELTY_WARNING

        with warnings.catch_warnings(record=True) as caught:
            warnings.filterwarnings("always", message=f".*{NOVELTY_WARNING}")
            summary = translate_other_rig(translator, motion, reference, timing, args, template_data)
        for note in dict.fromkeys(str(w.message) for w in caught if NOVELTY_WARNING in str(w.message)):
            print(f"novelty: {note}")  # a line of the summary, as on the training rig
        for other in (w for w in caught if NOVELTY_WARNING not in str(w.message)):
            warnings.warn_explicit(other.message, other.category, other.filename, other.lineno)
        print(summary)
        return 0
    if args.skeleton is not None and str(args.skeleton) == "child":
        args.skeleton = None
    translation, novelty = translate_with_novelty(
        translator, motion, timing=timing, reference=reference,
        foot_cleanup=False if args.no_foot_cleanup else None,
    )  # fmt: skip
    out = translation.motion
    print(f"translated {motion.n_frames} frames into {out.n_frames} ({timing} timing)")
    if novelty is not None:
        print(novelty.describe())
    print(write_motion(out, args.output, args.skeleton, template_data, translation.contacts))
    return 0
