"""Saving and loading a fitted :class:`~explorer.style.translator.Translator`'s state.

One ``.npz`` file: plain numeric arrays plus a JSON header (stored as a string
array), read back with ``allow_pickle=False``; nothing in it is pickled. The
factorizations kept for changing the order and the training alignments are not
saved: a loaded translator translates, streams and saves again; to change its order,
fit it again. ``Translator.save`` and ``Translator.load`` call these functions with the
translator or its class.
"""

from __future__ import annotations

import io
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import numpy as np

from explorer.align.imw import WarpParams
from explorer.errors import ExplorerError, ModelFileError
from explorer.formats.atomic import atomic_write
from explorer.formats.npz import read_npz
from explorer.motion.local import ROOT_CHANNELS, ChannelStats
from explorer.motion.skeleton import EndSite, Skeleton
from explorer.style.channel_model import ChannelModel
from explorer.style.guard.blend import Guard
from explorer.sysid.statespace import StateSpace

__all__ = ["save_translator", "load_translator", "FORMAT_NAME", "FORMAT_VERSION"]

FORMAT_NAME = "explorer-translator"
FORMAT_VERSION = 1
OPTIONAL_ARRAYS = ("input_basis", "output_basis", "singular_values", "passthrough")
T = TypeVar("T")
MAX_MODEL_BYTES = 256 * 2**20
"""Most bytes a model's arrays may take unpacked. Real models take far less: the
default on the sample pair unpacks to 0.11 MB, the poster's setting at the largest
order allowed (100, 28 per-joint models) to 2.5 MB."""
MAX_STATES = 1000
"""Most states of one model (the poster used 40)."""
MIN_FPS, MAX_FPS = 0.1, 10_000.0
"""Frame rates a model may declare (frame times of 0.1 ms to 10 s)."""


def _skeleton_doc(sk: Skeleton) -> dict:
    return {
        "names": list(sk.names),
        "parents": sk.parents.tolist(),
        "offsets": sk.offsets.tolist(),
        "channels": None if sk.channels is None else [list(c) for c in sk.channels],
        "end_sites": [[s.parent, list(s.offset)] for s in sk.end_sites],
        "up_axis": sk.up_axis,
    }


def save_translator(translator, path: str | Path) -> None:
    """Write a fitted translator to ``path`` (``.npz``) atomically.

    Raises
    ------
    NotFittedError
        When the translator has not been fitted.
    """
    translator._check_fitted()
    arrays: dict[str, np.ndarray] = {}
    for key, stats in (("adult", translator.adult_stats_), ("child", translator.child_stats_)):
        for field, value in stats.to_dict().items():
            arrays[f"{key}_stats_{field}"] = value
    if translator.has_rate_:
        for field, value in translator.rate_stats_.to_dict().items():
            arrays[f"rate_stats_{field}"] = value
    models = []
    for i, model in enumerate(translator.models_):
        arrays[f"model{i}_inputs"] = model.inputs
        arrays[f"model{i}_outputs"] = model.outputs
        entry = {"name": model.name, "supported_order": int(model.supported_order), "system": False}
        if model.system is not None:
            entry["system"] = True
            entry["dt"] = model.system.dt
            for name, value in model.system.to_dict().items():
                if name != "dt":
                    arrays[f"model{i}_{name}"] = np.asarray(value)
        for name in OPTIONAL_ARRAYS:
            value = getattr(model, name)
            entry[name] = value is not None
            if value is not None:
                arrays[f"model{i}_{name}"] = value
        models.append(entry)
    params = translator.get_params()
    guard = None
    if getattr(translator, "guard_", None) is not None:
        guard_arrays, guard = translator.guard_.to_arrays()
        arrays.update(guard_arrays)
    header = {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "params": params,
        "fps": translator.fps_,
        "has_rate": translator.has_rate_,
        "n_channels": translator.n_channels_,
        "height_ratio": translator.height_ratio_,
        "rate_range": list(translator.rate_range_) if translator.has_rate_ else None,
        "skeleton": _skeleton_doc(translator.skeleton_),
        "output_skeleton": _skeleton_doc(translator.output_skeleton_),
        "models": models,
        "rate": [translator.rate_rule_, translator.rate_],
        "guard": guard,
    }
    arrays["header"] = np.array(json.dumps(header))
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    with atomic_write(path, "wb") as handle:
        handle.write(buffer.getvalue())


def load_translator(path: str | Path, make: Callable[..., T]) -> T:
    """Read a translator written by :func:`save_translator`.

    ``make(**params)`` builds the unfitted translator from the saved constructor parameters
    (the translator's class); its fitted state is then set from the file.

    Everything in the file is checked before it is used: the archive's sizes before
    anything is inflated (:func:`explorer.formats.npz.read_npz`), then every header
    field and array: types, finite values, shapes against each other and against the
    declared channel count, column indices within range. Nothing is unpickled.

    Raises
    ------
    ModelFileError
        Missing, truncated, corrupt, tampered or oversized file, or a file that is not
        an explorer model; the message names the file and the first problem found.
    """
    path = Path(path)
    if not path.is_file():
        raise ModelFileError(f"{path}: no such model file")
    arrays = read_npz(path, ModelFileError, max_bytes=MAX_MODEL_BYTES)
    try:
        return _translator_from(arrays, make)
    except ModelFileError as exc:
        raise ModelFileError(f"{path}: {exc}") from None
    except (ExplorerError, KeyError, TypeError, ValueError, RecursionError, np.linalg.LinAlgError) as exc:
        raise ModelFileError(f"{path}: not a valid explorer model ({type(exc).__name__}: {exc})") from None


def _translator_from(arrays: dict[str, np.ndarray], make: Callable[..., T]) -> T:
    header = _header(arrays)
    params = _get(header, "params", dict, "header")
    params = dict(params)
    warp = params.pop("warp_params", None)
    _check(warp is None or isinstance(warp, dict), "params.warp_params is not an object")
    translator = make(**params, warp_params=None if warp is None else WarpParams(**warp))
    translator.fps_ = _number(header, "fps", MIN_FPS, MAX_FPS)
    translator.has_rate_ = _get(header, "has_rate", bool, "header")
    translator.height_ratio_ = _number(header, "height_ratio", 1e-6, 1e6)  # any model fit() makes
    translator.skeleton_ = _skeleton_from(_get(header, "skeleton", dict, "header"), "skeleton")
    translator.output_skeleton_ = _skeleton_from(
        _get(header, "output_skeleton", dict, "header"), "output_skeleton"
    )
    _check(
        translator.output_skeleton_.same_structure(translator.skeleton_),
        "output_skeleton does not have the joints of skeleton",
    )
    c = 3 * translator.skeleton_.n_joints + len(ROOT_CHANNELS)
    n_channels = _get(header, "n_channels", int, "header")
    _check(n_channels == c, f"n_channels is {n_channels}, the skeleton has {c} channels")
    translator.n_channels_ = c
    translator.adult_stats_ = _stats(arrays, "adult_stats_", c)
    translator.child_stats_ = _stats(arrays, "child_stats_", c)
    n_out = c + (1 if translator.has_rate_ else 0)
    if translator.has_rate_:
        translator.rate_stats_ = _stats(arrays, "rate_stats_", 1)
        rate_range = _get(header, "rate_range", list, "header")
        _check(len(rate_range) == 2, "rate_range must hold two numbers")
        low, high = (_number({"rate_range": v}, "rate_range", 1e-6, 1e6) for v in rate_range)
        _check(low <= high, f"rate_range {rate_range} is not increasing")
        translator.rate_range_ = (low, high)
    entries = _get(header, "models", list, "header")
    _check(len(entries) > 0, "it holds no models")
    models = []
    for i, entry in enumerate(entries):
        where = f"model {i}"
        _check(isinstance(entry, dict), f"{where} is not an object")
        name = _get(entry, "name", str, where)
        inputs = _indices(arrays, f"model{i}_inputs", 0, c)
        outputs = _indices(arrays, f"model{i}_outputs", 0, n_out)
        _check(outputs.size > 0, f"{where} ({name}) has no outputs")
        extra = {}
        for key in OPTIONAL_ARRAYS:
            extra[key] = _array(arrays, f"model{i}_{key}") if _get(entry, key, bool, where) else None
        system = None
        if _get(entry, "system", bool, where):
            matrices = {k: _array(arrays, f"model{i}_{k}", "f") for k in ("A", "B", "C", "D")}
            system = StateSpace.from_dict({**matrices, "dt": _number(entry, "dt", 1 / MAX_FPS, 1 / MIN_FPS)})
            _check_system(where, system, inputs, outputs, extra)
        passthrough = extra["passthrough"]
        if passthrough is not None:
            passthrough = _indices(arrays, f"model{i}_passthrough", -1, c)
            _check(passthrough.shape == outputs.shape, f"{where}: passthrough does not match its outputs")
        singular_values = extra["singular_values"]
        if singular_values is not None:
            singular_values = _array(arrays, f"model{i}_singular_values", "f", ndim=1)
        supported = _get(entry, "supported_order", int, where)
        _check(supported >= 0, f"{where}: supported_order is negative")
        models.append(
            ChannelModel(
                name, inputs, outputs, system, extra["input_basis"], extra["output_basis"], singular_values,
                supported, passthrough,
            )
        )  # fmt: skip
    translator.models_ = tuple(models)
    rate = header.get("rate") or ["none (older model file)", 1.0]  # older files: keep the input's rate
    _check(
        isinstance(rate, list) and len(rate) == 2 and isinstance(rate[0], str),
        "rate must be [rule, number]",
    )
    translator.rate_rule_ = rate[0]
    translator.rate_ = _number({"rate": rate[1]}, "rate", 1e-3, 1e3)
    guard = header.get("guard")
    _check(guard is None or isinstance(guard, dict), "guard is not an object")
    try:
        translator.guard_ = None if guard is None else Guard.from_arrays(arrays, guard)
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise _invalid(f"guard is not valid ({type(exc).__name__}: {exc})") from None
    if translator.guard_ is not None:
        _check_guard(translator.guard_, len(models))
    translator.identifications_ = {}
    translator.experiments_ = {}
    translator.alignments_ = ()
    return translator


# ---------------------------------------------------------------------- checks
def _invalid(problem: str) -> ModelFileError:
    """A field of the file that is not what a model file holds (``problem``: which and why)."""
    return ModelFileError(f"not a valid explorer model ({problem})")


def _check(condition: bool, problem: str) -> None:
    if not condition:
        raise _invalid(problem)


def _header(arrays: dict[str, np.ndarray]) -> dict:
    raw = arrays.get("header")
    _check(raw is not None, "it has no header")
    _check(raw.dtype.kind == "U" and raw.shape == (), "the header is not a text")
    try:
        header = json.loads(str(raw))
    except RecursionError:
        raise _invalid("the header is nested too deeply") from None
    except json.JSONDecodeError as exc:
        raise _invalid(f"the header is not JSON: {exc}") from None
    _check(isinstance(header, dict), f"the header is a JSON {type(header).__name__}, not an object")
    if header.get("format") != FORMAT_NAME:
        raise ModelFileError(f"not an explorer model (format {header.get('format')!r})")
    if header.get("version") != FORMAT_VERSION:
        raise ModelFileError(
            f"model format version {header.get('version')!r} is not supported "
            f"(this explorer reads version {FORMAT_VERSION})"
        )
    return header


def _get(doc: dict, key: str, kind: type, where: str):
    _check(key in doc, f"{where} lacks {key!r}")
    value = doc[key]
    ok = isinstance(value, kind) and not (kind is int and isinstance(value, bool))
    _check(ok, f"{where}: {key!r} is {type(value).__name__} {value!r:.40}, not {kind.__name__}")
    return value


def _number(doc: dict, key: str, low: float, high: float) -> float:
    value = doc.get(key)
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    _check(ok, f"{key} is {value!r:.40}, not a number")
    _check(math.isfinite(value) and low <= value <= high, f"{key} {value!r} is outside {low:g} .. {high:g}")
    return float(value)


def _array(
    arrays: dict[str, np.ndarray], key: str, kinds: str = "biuf", ndim: int | None = None
) -> np.ndarray:
    _check(key in arrays, f"array {key!r} is missing")
    value = arrays[key]
    _check(value.dtype.kind in kinds, f"array {key!r} has dtype {value.dtype}, not a number type")
    _check(ndim is None or value.ndim == ndim, f"array {key!r} has {value.ndim} dimensions, expected {ndim}")
    if value.dtype.kind == "f":
        _check(bool(np.all(np.isfinite(value))), f"array {key!r} has values that are not finite")
    return value


def _indices(arrays: dict[str, np.ndarray], key: str, low: int, high: int) -> np.ndarray:
    """A 1-D array of column indices in ``low .. high - 1``."""
    value = _array(arrays, key, "iu", ndim=1)
    if value.size:
        _check(
            int(value.min()) >= low and int(value.max()) < high,
            f"array {key!r} has column indices outside {low} .. {high - 1}",
        )
    return value.astype(np.intp)


def _stats(arrays: dict[str, np.ndarray], prefix: str, n: int) -> ChannelStats:
    mean = _array(arrays, f"{prefix}mean", "biuf")
    std = _array(arrays, f"{prefix}std", "biuf")
    constant = _array(arrays, f"{prefix}constant", "b")
    for key, value in (("mean", mean), ("std", std), ("constant", constant)):
        _check(value.shape == (n,), f"{prefix}{key} has shape {value.shape}, expected ({n},)")
    _check(bool(np.all(std > 0)), f"{prefix}std has values that are not positive")
    return ChannelStats.from_dict({"mean": mean, "std": std, "constant": constant})


def _check_system(where: str, system: StateSpace, inputs, outputs, extra: dict) -> None:
    """The model's matrices fit its columns and bases, and its equilibrium exists."""
    m, p = inputs.size, outputs.size
    basis_in, basis_out = extra["input_basis"], extra["output_basis"]
    if basis_in is not None:
        _check(
            basis_in.dtype.kind == "f" and basis_in.shape == (m, system.n_inputs),
            f"{where}: input_basis has shape {basis_in.shape}, expected ({m}, {system.n_inputs})",
        )
        _check(bool(np.all(np.isfinite(basis_in))), f"{where}: input_basis is not finite")
    else:
        _check(system.n_inputs == m, f"{where}: B has {system.n_inputs} columns for {m} inputs")
    if basis_out is not None:
        _check(
            basis_out.dtype.kind == "f" and basis_out.shape == (p, system.n_outputs),
            f"{where}: output_basis has shape {basis_out.shape}, expected ({p}, {system.n_outputs})",
        )
        _check(bool(np.all(np.isfinite(basis_out))), f"{where}: output_basis is not finite")
    else:
        _check(system.n_outputs == p, f"{where}: C has {system.n_outputs} rows for {p} outputs")
    _check(system.n_states <= MAX_STATES, f"{where}: {system.n_states} states, more than {MAX_STATES}")
    try:  # the equilibrium translation starts from: (I - A) x = B u must be solvable
        gain = np.linalg.solve(np.eye(system.n_states) - system.A, system.B)
    except np.linalg.LinAlgError:
        gain = None
    ok = gain is not None and bool(np.all(np.isfinite(gain)))
    _check(ok, f"{where}: its A has an eigenvalue at 1, so it has no equilibrium")


def _skeleton_from(doc: dict, where: str) -> Skeleton:
    names = _get(doc, "names", list, where)
    _check(all(isinstance(n, str) for n in names), f"{where}: names are not all text")
    parents = _get(doc, "parents", list, where)
    _check(
        all(isinstance(v, int) and not isinstance(v, bool) for v in parents),
        f"{where}: parents are not integers",
    )
    offsets = _get(doc, "offsets", list, where)
    _check(all(_is_vector(v) for v in offsets), f"{where}: offsets are not lists of 3 numbers")
    channels = doc.get("channels")
    if channels is not None:
        _check(
            isinstance(channels, list) and all(
                isinstance(cs, list) and all(isinstance(x, str) for x in cs) for cs in channels
            ),
            f"{where}: channels are not lists of names",
        )  # fmt: skip
        channels = tuple(tuple(cs) for cs in channels)
    sites = []
    for site in _get(doc, "end_sites", list, where):
        _check(
            isinstance(site, list) and len(site) == 2 and isinstance(site[0], int) and _is_vector(site[1]),
            f"{where}: an end site is not [parent, [x, y, z]]",
        )
        sites.append(EndSite(int(site[0]), tuple(float(v) for v in site[1])))
    up = doc.get("up_axis")
    _check(
        up is None or (isinstance(up, int) and not isinstance(up, bool)), f"{where}: up_axis is not 0, 1 or 2"
    )
    return Skeleton(
        tuple(names), np.array(parents, dtype=np.int64).reshape(-1), np.array(offsets, float).reshape(-1, 3),
        channels, tuple(sites), up,
    )  # fmt: skip


def _is_vector(value) -> bool:
    return (
        isinstance(value, list)
        and len(value) == 3
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
    )


def _check_guard(guard, n_models: int) -> None:
    """Shapes and values of the guard's arrays, so a tampered file fails here, not in translate."""
    g = len(guard.names)
    _check(g == n_models, f"guard has {g} groups, the file {n_models} models")
    for key in ("weights", "known"):
        table = getattr(guard, key)
        if table is None and key == "known":
            continue
        _check(
            isinstance(table, np.ndarray) and table.dtype.kind == "f" and table.shape == (g, 4),
            f"guard {key} must be a ({g}, 4) float array",
        )
        _check(bool(np.all(np.isfinite(table))), f"guard {key} holds NaN or infinite values")
    _check(
        np.isfinite(guard.smoothing) and 0.0 <= guard.smoothing <= 1.0,
        f"guard smoothing must be 0 to 1 seconds, got {guard.smoothing!r}",
    )
    low, high = guard.input_low, guard.input_high
    _check(low.ndim == 1 and low.shape == high.shape, "guard input_low/input_high shapes differ")
    # an unbounded side (+-inf: a channel the models do not clamp) is valid; NaN or low > high is not
    _check(not bool(np.isnan(low).any() or np.isnan(high).any()), "guard input range holds NaN")
    _check(bool(np.all(low <= high)), "guard input range is not increasing")
    reference = guard.reference
    frames = reference.frames
    _check(frames.ndim == 2 and frames.shape[1] == low.size, "guard reference frames have the wrong width")
    _check(bool(np.all(np.isfinite(frames))), "guard reference frames are not finite")
    _check(len(reference.groups) == g, "guard reference has the wrong number of groups")
    for cols in reference.groups:
        _check(
            cols.dtype.kind in "iu" and (cols.size == 0 or (cols.min() >= 0 and cols.max() < low.size)),
            "guard reference columns are out of range",
        )
    for key in ("familiar", "novel"):
        values = np.asarray(getattr(reference, key))
        valid = values.shape == (g,) and bool(np.all(np.isfinite(values)))
        _check(valid, f"guard {key} distances are invalid")
