"""``explorer demo [--out DIR]``: the main job, end to end on the sample data.

Fits a translator on the sample adult/child jump pair, translates the adult's second take,
writes the child-like BVH and prints the evaluation against the sample child beside
the three baselines.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from pathlib import Path

from explorer.errors import OutputError
from explorer.formats.atomic import atomic_write
from explorer.formats.output_paths import check_outputs

ROOT = Path(__file__).resolve().parents[2]


def add_parser(subparsers) -> None:
    """Register the subcommand."""
    p = subparsers.add_parser(
        "demo", help="fit, translate, export and evaluate on the sample data (the README's main job)"
    )
    p.add_argument("--out", type=Path, default=Path("demo_out"), help="output folder (default demo_out)")
    p.add_argument("--samples", type=Path, help="sample folder (default: data_samples/, made if missing)")
    p.add_argument("--render", action="store_true", help="also render the overlay as PNG (PyVista)")
    p.set_defaults(run=run)


def sample_folder(given: Path | None, out: Path) -> Path:
    """The sample data: the given folder, the project's data_samples/, or freshly generated."""
    if given is not None:
        return given
    bundled = ROOT / "data_samples"
    if (bundled / "adult_jump.bvh").is_file():
        return bundled
    from explorer.samples import generate_samples

    target = out / "samples"
    generate_samples(target)
    return target


SAMPLE_FILES = ("adult_jump.bvh", "child_jump.bvh", "adult2_jump.bvh")
#: One line per row of the evaluation table: what the method is.
METHOD_LINES = {
    "translated": "the fitted per-joint dynamic models, guarded, retimed at the pair's constant rate",
    "identity": "the adult input unchanged",
    "scaling": "the input scaled to the child's height, its time by the square root of that ratio",
    "statsmap": "per-channel mean and deviation of the child over those of the adult (a static map)",
}
OUTPUT_FILES = ("translator.npz", "adult2_childlike.bvh", "evaluation.json")


def check_demo_outputs(args: argparse.Namespace) -> None:
    """Refuse an output folder that is a file, or outputs that are the sample inputs."""
    if args.out.exists() and not args.out.is_dir():
        raise OutputError(args.out, "is not a folder; --out names the folder the demo writes into")
    names = OUTPUT_FILES + (("overlay.png",) if args.render else ())
    samples = args.samples if args.samples is not None else ROOT / "data_samples"
    check_outputs([args.out / name for name in names], [samples / name for name in SAMPLE_FILES])


def run(args: argparse.Namespace) -> int:
    """Run the demo."""
    from explorer.cli.translate import translate_with_novelty
    from explorer.evaluate.baselines import baseline_translations
    from explorer.evaluate.metrics import compare, format_table
    from explorer.export.write import write_motion
    from explorer.formats.bvh import read_bvh
    from explorer.style.translator import Translator

    check_demo_outputs(args)
    samples = sample_folder(args.samples, args.out)
    load = lambda name: read_bvh(samples / name).to_motion()  # noqa: E731
    adult, child, adult2 = (load(name) for name in SAMPLE_FILES)
    print(f"training pair: {adult.name} ({adult.n_frames} frames) -> {child.name} ({child.n_frames} frames)")
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        translator = Translator().fit([(adult, child)])
    print(f"fitted {len(translator.models_)} per-joint models in {time.perf_counter() - start:.2f} s")
    args.out.mkdir(parents=True, exist_ok=True)
    model_path = args.out / "translator.npz"
    translator.save(model_path)
    translation, novelty = translate_with_novelty(translator, adult2)
    out = translation.motion
    bvh_path = args.out / "adult2_childlike.bvh"
    timing = translator.timing
    print(f"translated {adult2.name}: {adult2.n_frames} frames -> {out.n_frames} ({timing} timing)")
    if novelty is not None:
        print(novelty.describe())
    print(write_motion(out, bvh_path, feet=translation.contacts))
    methods = {"translated": out, **baseline_translations([(adult, child)], adult2)}
    results = compare(methods, child)
    print(f"\nevaluation against {child.name} (baselines fitted on the training pair):")
    print(format_table(results))
    for name in results:
        print(f"  {name}: {METHOD_LINES[name]}")
    with atomic_write(args.out / "evaluation.json", "w", encoding="utf-8") as handle:
        json.dump({name: r.to_dict(per_joint=True) for name, r in results.items()}, handle, indent=1)
    print(f"\nwrote {model_path}, {bvh_path} and {args.out / 'evaluation.json'}")
    if args.render:
        from explorer.view.render import render_frame

        png = render_frame([adult2, child, out], args.out / "overlay.png", frame=out.n_frames // 2)
        print(f"wrote {png}")
    return 0
