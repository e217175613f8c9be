"""What a batch worker does with one file: read, translate, write atomically, report.

The functions here run in worker processes (local or on a Dask cluster) and are
plain module-level functions of picklable arguments. The model travels once per
worker as the model file's bytes (:class:`ModelPayload`) and is loaded once per
worker process (cached by its SHA-256).
"""

from __future__ import annotations

import functools
import hashlib
import tempfile
import threading
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

__all__ = ["ModelPayload", "TranslateTask", "translate_file", "failure_entry"]


@dataclass(frozen=True)
class ModelPayload:
    """A model file's bytes and their SHA-256 (hex)."""

    sha256: str
    data: bytes

    @classmethod
    def read(cls, path: str | Path) -> ModelPayload:
        """The payload of a model file."""
        data = Path(path).read_bytes()
        return cls(hashlib.sha256(data).hexdigest(), data)


@dataclass(frozen=True)
class TranslateTask:
    """One file to translate.

    Attributes
    ----------
    input, output
        Absolute paths (the output's format follows its suffix).
    fps
        Rate Kinect CSVs are resampled to.
    timing
        ``"learned"`` or ``"input"``; None for the model's.
    skeleton
        BVH template to write onto, or None.
    """

    input: str
    output: str
    fps: float = 30.0
    timing: str | None = None
    skeleton: str | None = None


_MODELS: dict[str, object] = {}
_LOCK = threading.Lock()


def load_payload(payload: ModelPayload):
    """The translator in ``payload``, loaded once per process."""
    with _LOCK:
        model = _MODELS.get(payload.sha256)
        if model is None:
            from explorer.style.translator import Translator

            with tempfile.TemporaryDirectory(prefix="explorer-model-") as tmp:
                path = Path(tmp) / "model.npz"
                path.write_bytes(payload.data)
                model = Translator.load(path)
            _MODELS.clear()
            _MODELS[payload.sha256] = model
    return model


@functools.lru_cache(maxsize=4)
def read_template(path: Path):
    """The ``--skeleton`` template BVH, read once per process (not once per file)."""
    from explorer.formats.bvh import read_bvh

    return read_bvh(path)


def _entry(task: TranslateTask, model_sha256: str | None) -> dict:
    return {
        "input": task.input, "output": task.output, "status": "error", "frames_in": None,
        "frames_out": None, "duration": None, "seconds": None, "error": None, "input_sha256": None,
        "model_sha256": model_sha256,
    }  # fmt: skip


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def translate_file(task: TranslateTask, payload: ModelPayload) -> dict:
    """Translate one file and write its output atomically; never raises for a bad file.

    Returns
    -------
    dict
        The manifest entry (see :mod:`explorer.batch.manifest`): status ``"ok"``, or
        ``"error"`` with a one-line message naming the file.
    """
    from explorer.batch.manifest import sha256_file
    from explorer.errors import ExplorerError
    from explorer.threads import blas_threads

    start = time.perf_counter()
    entry = _entry(task, payload.sha256)
    try:
        # one file per worker, side by side: BLAS threads of their own would fight over the cores;
        # through blas_threads the limit also holds inside the translator's decorated calls
        with blas_threads(1), warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            from explorer.export.write import write_motion
            from explorer.formats.io import load_motion
            from explorer.rig.translate import translate_from_rig

            entry["input_sha256"] = sha256_file(task.input)
            translator = load_payload(payload)
            motion = load_motion(task.input, fps=task.fps)
            entry["frames_in"] = motion.n_frames
            translation = translate_from_rig(translator, motion, task.timing)  # shared by threads: a value
            out, feet = translation.motion, translation.contacts
            template = None if task.skeleton is None else Path(task.skeleton)
            write_motion(
                out, Path(task.output), template, None if template is None else read_template(template), feet
            )
            entry.update(status="ok", frames_out=out.n_frames, duration=round(out.duration, 6))
        notes = sorted({_one_line(w.message) for w in caught})
        if notes:
            entry["warnings"] = notes[:3]
    except ExplorerError as exc:
        entry["error"] = _one_line(exc)
    except OSError as exc:
        where = exc.filename or task.input
        entry["error"] = _one_line(f"{where}: {exc.strerror or exc}")
    except Exception as exc:  # a bug or a file no check foresaw: report it, go on with the batch
        entry["error"] = _one_line(f"{task.input}: unexpected {type(exc).__name__}: {exc}")
    entry["seconds"] = round(time.perf_counter() - start, 4)
    return entry


def failure_entry(task: TranslateTask, model_sha256: str, exc: BaseException) -> dict:
    """The entry of a file whose worker failed (died, lost connection): no input hash, so
    ``--resume`` tries it again."""
    entry = _entry(task, model_sha256)
    entry["error"] = _one_line(f"{task.input}: worker failed ({type(exc).__name__}: {exc})")
    return entry
