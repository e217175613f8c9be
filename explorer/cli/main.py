"""Entry point of the ``explorer`` command.

Every subcommand module exposes ``add_parser(subparsers)`` and ``run(args) -> int``.
Errors that explorer raises on purpose become a one-line message on stderr and
exit status 1; nothing prints a traceback for bad input.

Start-up stays light (``explorer --help`` imports no numpy, scipy or front end;
tests/test_cli_lazy.py checks it): at module level a subcommand imports only
modules without numpy (``explorer.cli.options``, ``explorer.errors``, ``explorer.limits``, the
``settings`` modules such as :mod:`explorer.align.settings` and
:mod:`explorer.style.settings`, :mod:`explorer.view.theme`), and imports its back
end inside ``run()`` or the helper that needs it. A constant an option needs
(choices, defaults, limits) lives in such a light module and the back-end module
re-exports it; annotations use ``if TYPE_CHECKING:`` imports.
"""

from __future__ import annotations

import os

# The models are many small dense problems (one per joint): on the 2-core machines
# measured here, BLAS threads fighting over the cores made fitting the poster preset
# 11x slower (65 s against 5.8 s) when anything else ran. One thread unless the user
# asks for more; this must happen before numpy is imported.
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

import argparse  # noqa: E402
import sys  # noqa: E402
from collections.abc import Sequence  # noqa: E402

from explorer import __version__  # noqa: E402
from explorer.errors import ExplorerError  # noqa: E402
from explorer.formats.atomic import install_cleanup_handlers  # noqa: E402
from explorer.threads import blas_threads  # noqa: E402

SUBCOMMANDS = ("info", "convert", "align", "fit", "translate", "batch", "evaluate", "demo", "view", "render")


def _modules():
    import importlib

    for name in SUBCOMMANDS:
        try:
            yield importlib.import_module(f"explorer.cli.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"explorer.cli.{name}":
                raise


NUMERIC_GUARDED = ("info", "convert", "align", "fit", "translate", "evaluate", "demo")
"""Commands in which a numerical warning (overflow, invalid value, division by zero) is an
error naming the inputs (:func:`explorer.numerics.numeric_errors`); the GUI ones are left out."""

_OUTPUTS = ("output", "json", "plot", "out", "gif", "screenshot")


def _inputs(args: argparse.Namespace) -> str:
    """The command's input files, for a message: ``"a.bvh, c.bvh"``."""
    files: list[str] = []
    for key, value in vars(args).items():
        if key in _OUTPUTS:
            continue
        for item in value if isinstance(value, list) else [value]:
            for path in item if isinstance(item, (list, tuple)) else [item]:
                if isinstance(path, os.PathLike):
                    files.append(os.fspath(path))
    return ", ".join(files) or f"explorer {args.command}"


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every available subcommand."""
    parser = argparse.ArgumentParser(
        prog="explorer",
        description="Turn adult motion capture into child-like motion; see, tune and export it.",
    )
    parser.add_argument("--version", action="version", version=f"explorer {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    subparsers.required = True
    for module in _modules():
        module.add_parser(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    install_cleanup_handlers()  # SIGTERM / SIGHUP remove a half-written output's temporary file
    try:
        # the thread limit above only holds where numpy was not loaded yet; a caller that
        # runs main() in its own process (a test, a notebook) gets it from threadpoolctl,
        # so its results are the same as the command's and its worker processes'
        with blas_threads():
            if args.command not in NUMERIC_GUARDED:
                return int(args.run(args) or 0)
            from explorer.numerics import numeric_errors

            with numeric_errors(_inputs(args)):
                return int(args.run(args) or 0)
    except ExplorerError as exc:
        print(f"explorer {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # the reader went away (`explorer info X | head`): stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"explorer {args.command}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"explorer {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
