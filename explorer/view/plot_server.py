"""The plots' child process: reads requests on its input, writes paintings on its output.

Started by :class:`~explorer.view.plot_painter.PlotPainter` as ``python -m
explorer.view.plot_server``; each message is a pickled ``(number, PlotRequest)``
answered by ``(number, Painting)``, in order. It runs at a lowered priority, so that
the window's renders get the cores first, and ends at the end of its input. Its own
standard output is the answers' channel: anything else printed goes to standard error.
"""

from __future__ import annotations

import os
import sys
import traceback

from explorer.threads import BACKGROUND_NICENESS


def serve(requests, answers) -> None:
    """Answer every request read from ``requests`` on ``answers`` until the input ends."""
    from explorer.view.plot_painter import Painting, paint, read_message, write_message

    while True:
        try:
            number, request = read_message(requests)
        except EOFError:
            return
        try:
            painting = paint(request)
        except Exception as error:  # shown by the window as a message
            traceback.print_exc(file=sys.stderr)
            painting = Painting(error=f"{type(error).__name__}: {error}")
        write_message(answers, (number, painting))


def main() -> None:
    """Serve on the process' standard input and output."""
    answers = os.fdopen(os.dup(sys.stdout.fileno()), "wb")
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())  # stray prints must not corrupt the answers
    if hasattr(os, "nice"):
        try:
            os.nice(BACKGROUND_NICENESS)
        except OSError:
            pass
    os.environ.setdefault("MPLBACKEND", "Agg")
    serve(sys.stdin.buffer, answers)


if __name__ == "__main__":
    main()
