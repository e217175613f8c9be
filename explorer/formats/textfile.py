"""Reading a text input file with the project's errors (never a raw OSError)."""

from __future__ import annotations

from pathlib import Path

from explorer.errors import FormatError

__all__ = ["read_text_file"]


def read_text_file(path: str | Path, encoding: str = "utf-8") -> str:
    """The whole text of ``path``.

    Raises
    ------
    FormatError
        Missing file, a folder, undecodable bytes or an unreadable file; the message
        names the file.
    """
    path = Path(path)
    try:
        return path.read_text(encoding=encoding, errors="strict")
    except FileNotFoundError:
        raise FormatError(path, "no such file") from None
    except IsADirectoryError:
        raise FormatError(path, "is a folder, not a file") from None
    except UnicodeDecodeError:
        raise FormatError(path, "not a text file") from None
    except OSError as exc:
        raise FormatError(path, f"cannot be read ({exc.strerror})") from None
