"""``python -m explorer.samples --out data_samples``: regenerate the sample data set."""

from __future__ import annotations

import argparse
import sys

from explorer.limits import FPS
from explorer.samples.generator import SAMPLE_FPS, generate_samples


def main(argv: list[str] | None = None) -> int:
    """Parse the command line, write the samples and list the files written."""
    parser = argparse.ArgumentParser(
        prog="python -m explorer.samples",
        description="Write the procedural adult jump, its child-like version and the adult's "
        "second take (BVH and Kinect CSV) and the child-to-adult true time warp.",
    )
    parser.add_argument("--out", default="data_samples", help="output folder (default: data_samples)")
    parser.add_argument(
        "--fps",
        type=FPS,
        default=SAMPLE_FPS,
        help=f"BVH frame rate (default: {SAMPLE_FPS:g}; the committed files use the default)",
    )
    parser.add_argument("--no-kinect", action="store_true", help="skip the Kinect CSV files")
    args = parser.parse_args(argv)
    paths = generate_samples(args.out, fps=args.fps, kinect=not args.no_kinect)
    for key, path in paths.items():
        print(f"{key:16s} {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
