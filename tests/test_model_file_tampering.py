"""Tampered or damaged model files: each one refused with one ModelFileError, memory bounded.

The corpus is made here from a real model fitted on the sample jump pair: one change per
file (the header, the declared sizes, the indices, the statistics, the matrices, the
zip layer). Every file must give a ModelFileError that names it, nothing else; the
untouched file must still load and translate. The zip bomb and the huge declared
arrays are loaded in a subprocess whose address space is capped at 2 GiB.
"""

from __future__ import annotations

import io
import json
import os
import struct
import subprocess
import sys
import textwrap
import warnings
import zipfile
import zlib
from pathlib import Path

import numpy as np
import pytest

from explorer.errors import ModelFileError
from explorer.formats.bvh import read_bvh
from explorer.style.model_file import MAX_MODEL_BYTES
from explorer.style.translator import Translator

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "data_samples"


@pytest.fixture(scope="module")
def model(tmp_path_factory) -> tuple[Path, dict[str, np.ndarray]]:
    """A real model file and its arrays."""
    adult, child = (read_bvh(SAMPLES / f"{n}_jump.bvh").to_motion() for n in ("adult", "child"))
    path = tmp_path_factory.mktemp("model") / "model.npz"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the identification's notes on reflected poles
        Translator(progress=False).fit([(adult, child)]).save(path)
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    return path, arrays


def _save(path: Path, arrays: dict[str, np.ndarray]) -> Path:
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    path.write_bytes(buffer.getvalue())
    return path


def _with_header(arrays: dict, change) -> dict:
    header = json.loads(str(arrays["header"]))
    out = change(header)
    text = out if isinstance(out, str) else json.dumps(header if out is None else out)
    return {**arrays, "header": np.array(text)}


def _set(key: str, value):
    def change(header):
        header[key] = value

    return change


def _model0(key: str, value):
    def change(header):
        header["models"][0][key] = value

    return change


def _array(arrays: dict, key: str, value) -> dict:
    return {**arrays, key: np.asarray(value)}


def _first_system(arrays: dict) -> int:
    header = json.loads(str(arrays["header"]))
    return next(i for i, m in enumerate(header["models"]) if m["system"])


DEEP = "[" * 200_000 + "]" * 200_000

HEADER_CASES = {
    "header is a list": lambda h: [1, 2],
    "header is a number": lambda h: 3,
    "header is a string": lambda h: "model",
    "header nested deeply": lambda h: DEEP,
    "params nested deeply": lambda h: json.dumps(h)[:-1] + ', "extra": ' + DEEP + "}",
    "header not JSON": lambda h: "{'format': ",
    "wrong format name": _set("format", "something-else"),
    "future version": _set("version", 99),
    "fps is the string nan": _set("fps", "nan"),
    "fps is NaN": _set("fps", float("nan")),
    "fps is infinite": _set("fps", float("inf")),
    "fps is zero": _set("fps", 0),
    "fps is negative": _set("fps", -30),
    "fps is absurd": _set("fps", 1e300),
    "fps is a boolean": _set("fps", True),
    "no models": _set("models", []),
    "models not a list": _set("models", {"a": 1}),
    "model entry a number": _set("models", [7]),
    "huge channel count": _set("n_channels", 10**12),
    "channel count a string": _set("n_channels", "97"),
    "height ratio NaN": _set("height_ratio", float("nan")),
    "has_rate a string": _set("has_rate", "yes"),
    "rate range reversed": _set("rate_range", [3.0, 0.5]),
    "rate range of strings": _set("rate_range", ["a", "b"]),
    "rate range too short": _set("rate_range", [1.0]),
    "guard smoothing negative": lambda h: h["guard"].update(smoothing=-0.1),
    "guard smoothing NaN": lambda h: h["guard"].update(smoothing=float("nan")),
    "guard smoothing a string": lambda h: h["guard"].update(smoothing="0.1"),
    "params a list": _set("params", [1]),
    "unknown parameter": lambda h: h["params"].update(colour="red"),
    "negative ridge": lambda h: h["params"].update(ridge=-1.0),
    "zero repeat": lambda h: h["params"].update(repeat=0),
    "absurd warp weight": lambda h: h["params"].update(
        warp_params={"scale_smoothness": -1.0, "offset_smoothness": 1.0}
    ),
    "skeleton names not text": lambda h: h["skeleton"].update(names=list(range(len(h["skeleton"]["names"])))),
    "skeleton parents out of order": lambda h: h["skeleton"]["parents"].reverse(),
    "skeleton offsets NaN": lambda h: h["skeleton"]["offsets"][1].__setitem__(0, float("nan")),
    "skeleton offsets short": lambda h: h["skeleton"]["offsets"][1].pop(),
    "skeleton missing": lambda h: h.pop("skeleton"),
    "end site parent out of range": lambda h: h["skeleton"]["end_sites"][0].__setitem__(0, 10**6),
    "output skeleton of another rig": lambda h: h["output_skeleton"].update(
        names=h["output_skeleton"]["names"][:-1],
        parents=h["output_skeleton"]["parents"][:-1],
        offsets=h["output_skeleton"]["offsets"][:-1],
        channels=h["output_skeleton"]["channels"][:-1],
        end_sites=[],
    ),  # fmt: skip
    "model name a number": _model0("name", 5),
    "model dt negative": lambda h: next(m for m in h["models"] if m["system"]).update(dt=-0.1),
    "model dt a string": lambda h: next(m for m in h["models"] if m["system"]).update(dt="0.03"),
    "supported order negative": _model0("supported_order", -3),
    "optional flag says an array that is missing": _model0("input_basis", True),
}


def _array_cases(arrays: dict) -> dict[str, dict]:
    c = arrays["adult_stats_mean"].shape[0]
    s = _first_system(arrays)
    A = arrays[f"model{s}_A"]
    return {
        "input index out of range": _array(arrays, f"model{s}_inputs", [c + 5]),
        "input index negative": _array(arrays, f"model{s}_inputs", [-1, 0, 1]),
        "input indices as floats": _array(arrays, f"model{s}_inputs", arrays[f"model{s}_inputs"] + 0.5),
        "input indices as text": _array(arrays, f"model{s}_inputs", ["0", "1", "2"]),
        "input indices 2-D": _array(arrays, f"model{s}_inputs", arrays[f"model{s}_inputs"][None, :]),
        "output index out of range": _array(arrays, f"model{s}_outputs", [c + 99, 0, 1]),
        "outputs empty": _array(arrays, f"model{s}_outputs", np.zeros(0, dtype=np.int64)),
        "outputs of another length than C": _array(
            arrays, f"model{s}_outputs", arrays[f"model{s}_outputs"][:1]
        ),
        "passthrough out of range": _array(arrays, f"model{s}_passthrough", np.full(3, c + 1)),
        "passthrough of another length": _array(arrays, f"model{s}_passthrough", np.zeros(1, dtype=np.int64)),
        "statistics of the wrong length": _array(arrays, "adult_stats_mean", arrays["adult_stats_mean"][:-1]),
        "child deviations of the wrong length": _array(arrays, "child_stats_std", np.ones(c + 1)),
        "zero deviation": _array(arrays, "child_stats_std", np.zeros(c)),
        "NaN mean": _array(arrays, "adult_stats_mean", np.full(c, np.nan)),
        "statistics missing": {k: v for k, v in arrays.items() if k != "child_stats_mean"},
        "constant flags not boolean": _array(arrays, "adult_stats_constant", np.zeros(c)),
        "rate statistics of length 2": _array(arrays, "rate_stats_mean", np.zeros(2)),
        "A not square": _array(arrays, f"model{s}_A", A[:-1]),
        "A with NaN": _array(arrays, f"model{s}_A", np.full_like(A, np.nan)),
        "A identity (no equilibrium)": _array(arrays, f"model{s}_A", np.eye(A.shape[0])),
        "A as text": _array(arrays, f"model{s}_A", A.astype(str)),
        "B with one column too many": _array(
            arrays, f"model{s}_B", np.hstack([arrays[f"model{s}_B"], arrays[f"model{s}_B"][:, :1]])
        ),
        "C of the wrong height": _array(arrays, f"model{s}_C", arrays[f"model{s}_C"][:1]),
        "D missing": {k: v for k, v in arrays.items() if k != f"model{s}_D"},
        "singular values 2-D": _array(arrays, f"model{s}_singular_values", np.ones((2, 2))),
        "header missing": {k: v for k, v in arrays.items() if k != "header"},
        "header a number array": _array(arrays, "header", np.arange(3)),
        "model arrays missing": {k: v for k, v in arrays.items() if not k.startswith("model")},
    }


def _expect_refused(path: Path) -> str:
    with pytest.raises(ModelFileError) as info:
        Translator.load(path)
    message = str(info.value)
    assert message.startswith(str(path)), message
    assert "\n" not in message
    return message


def test_the_untouched_model_loads_and_translates(model, tmp_path):
    path, arrays = model
    copy = _save(tmp_path / "copy.npz", arrays)
    adult2 = read_bvh(SAMPLES / "adult2_jump.bvh").to_motion()
    out = Translator.load(copy).translate(adult2).motion
    assert np.all(np.isfinite(out.positions)) and out.n_frames > 10


@pytest.mark.parametrize("case", sorted(HEADER_CASES))
def test_tampered_headers_are_refused(model, tmp_path, case):
    _, arrays = model
    path = _save(tmp_path / "tampered.npz", _with_header(arrays, HEADER_CASES[case]))
    _expect_refused(path)


def test_tampered_arrays_are_refused(model, tmp_path):
    _, arrays = model
    for case, changed in _array_cases(arrays).items():
        path = _save(tmp_path / f"{case.replace(' ', '_')}.npz", changed)
        message = _expect_refused(path)
        assert "Traceback" not in message, case


def test_pickled_object_arrays_are_refused_and_run_no_code(model, tmp_path):
    _, arrays = model
    marker = tmp_path / "ran"
    evil = np.array([_Evil(marker)], dtype=object)
    buffer = io.BytesIO()
    np.savez(buffer, **{**arrays, "model0_inputs": evil})
    path = tmp_path / "pickled.npz"
    path.write_bytes(buffer.getvalue())
    assert "object arrays" in _expect_refused(path)
    assert not marker.exists()


class _Evil:
    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


def test_flipped_bits_and_truncations_never_escape(model, tmp_path):
    path, _ = model
    raw = path.read_bytes()
    with zipfile.ZipFile(path) as archive:
        info = max(archive.infolist(), key=lambda i: i.compress_size)
    data_start = info.header_offset + 30 + len(info.filename.encode()) + len(info.extra)
    flipped = bytearray(raw)
    flipped[data_start + info.compress_size // 2] ^= 0x10
    target = tmp_path / "flipped.npz"
    target.write_bytes(bytes(flipped))
    assert "corrupt" in _expect_refused(target)
    rng = np.random.default_rng(9)
    outcomes = {"refused": 0, "loaded": 0}
    for k, position in enumerate(rng.integers(0, len(raw), size=60)):
        damaged = bytearray(raw)
        damaged[position] ^= 1 << int(rng.integers(0, 8))
        target = tmp_path / f"bit{k}.npz"
        target.write_bytes(bytes(damaged))
        try:
            Translator.load(target)  # a flip in a timestamp or a name's padding may be harmless
            outcomes["loaded"] += 1
        except ModelFileError as exc:
            assert str(exc).startswith(str(target))
            outcomes["refused"] += 1
    assert outcomes["refused"] > 40  # nearly every flip lands in compressed, CRC-checked data
    for length in (0, 1, 22, len(raw) // 3, len(raw) - 1):
        target = tmp_path / f"cut{length}.npz"
        target.write_bytes(raw[:length])
        _expect_refused(target)


def test_foreign_members_are_refused(model, tmp_path):
    path, _ = model
    target = tmp_path / "extra.npz"
    target.write_bytes(path.read_bytes())
    with zipfile.ZipFile(target, "a") as archive:
        archive.writestr("script.py", "print('hi')")
    assert "not a .npy array" in _expect_refused(target)


# ---------------------------------------------------------------- bounded memory
def _zip_member(name: str, compressed: bytes, size: int, crc: int) -> tuple[bytes, bytes]:
    """A local entry and its central directory entry (deflate, no ZIP64: size < 4 GiB)."""
    encoded = name.encode()
    local = struct.pack(
        "<IHHHHHIIIHH", 0x04034B50, 20, 0, 8, 0, 0, crc, len(compressed), size, len(encoded), 0
    )
    central = struct.pack(
        "<IHHHHHHIIIHHHHHII", 0x02014B50, 20, 20, 0, 8, 0, 0, crc, len(compressed), size, len(encoded),
        0, 0, 0, 0, 0, 0,
    )  # fmt: skip
    return local + encoded + compressed, central + encoded


def _write_zip(path: Path, members: list[tuple[str, bytes, int, int]]) -> Path:
    body, directory = b"", []
    for name, compressed, size, crc in members:
        local, central = _zip_member(name, compressed, size, crc)
        offset = len(body)
        body += local
        directory.append(central[:42] + struct.pack("<I", offset) + central[46:])
    cd = b"".join(directory)
    end = struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, len(members), len(members), len(cd), len(body), 0)
    path.write_bytes(body + cd + end)
    return path


def _npy_header(shape: tuple[int, ...]) -> bytes:
    buffer = io.BytesIO()
    np.lib.format.write_array_header_1_0(buffer, {"descr": "<f8", "fortran_order": False, "shape": shape})
    return buffer.getvalue()


def _deflate_zeros(prefix: bytes, total: int) -> bytes:
    """A raw deflate stream of ``prefix`` then zeros, ``total`` bytes in all, made without
    compressing them all: independent full-flushed blocks of 16 MiB repeated."""
    chunk = 1 << 24
    first = zlib.compressobj(9, zlib.DEFLATED, -15)
    head = first.compress(prefix + bytes(chunk - len(prefix))) + first.flush(zlib.Z_FULL_FLUSH)
    block = zlib.compressobj(9, zlib.DEFLATED, -15)
    zeros = block.compress(bytes(chunk)) + block.flush(zlib.Z_FULL_FLUSH)
    assert total % chunk == 0
    tail = zlib.compressobj(9, zlib.DEFLATED, -15).flush(zlib.Z_FINISH)
    return head + zeros * (total // chunk - 1) + tail


def _bombs(folder: Path, arrays: dict[str, np.ndarray]) -> list[Path]:
    header = arrays["header"]
    header_npy = io.BytesIO()
    np.lib.format.write_array(header_npy, header)
    header_bytes = header_npy.getvalue()
    header_member = (
        "header.npy",
        zlib.compress(header_bytes)[2:-4],
        len(header_bytes),
        zlib.crc32(header_bytes),
    )
    out = []
    # 1. a real zip bomb: a 3.5 GiB array of zeros in a file of about 3.5 MB
    size = 3584 * 2**20
    npy = _npy_header(((size - 128) // 8,))
    bomb = _deflate_zeros(npy, size)
    out.append(_write_zip(folder / "bomb.npz", [header_member, ("model0_A.npy", bomb, size, 0)]))
    # 2. a member whose .npy header declares 1.1 TiB in a few bytes (the size fields honest)
    small = _npy_header((2**37,)) + bytes(64)
    out.append(
        _write_zip(
            folder / "declared.npz",
            [header_member, ("model0_A.npy", zlib.compress(small)[2:-4], len(small), zlib.crc32(small))],
        )
    )
    # 3. the zip header lies: a small declared size over a stream that inflates to 3.5 GiB
    out.append(_write_zip(folder / "lying.npz", [header_member, ("model0_A.npy", bomb, 4096, 0)]))
    # 4. a real model whose header declares 10^12 channels
    out.append(_save(folder / "channels.npz", _with_header(arrays, _set("n_channels", 10**12))))
    return out


LOADER = textwrap.dedent(
    """
    import json, resource, sys
    resource.setrlimit(resource.RLIMIT_AS, (2 * 2**30, 2 * 2**30))
    # Linux keeps the pre-exec high-water mark (the parent's, through vfork): reset it, and
    # read this process's own peak (VmHWM) at the end
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
    except OSError:
        pass
    from explorer.errors import ModelFileError
    from explorer.style.translator import Translator
    results = {}
    for path in sys.argv[1:]:
        try:
            Translator.load(path)
            results[path] = "loaded"
        except ModelFileError as exc:
            results[path] = "ModelFileError: " + str(exc)
        except BaseException as exc:
            results[path] = f"{type(exc).__name__}: {exc}"
    try:
        status = open("/proc/self/status").read().splitlines()
        peak = next(int(line.split()[1]) for line in status if line.startswith("VmHWM:")) * 1024
    except (OSError, StopIteration):
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    print(json.dumps({"results": results, "peak": peak}))
    """
)


def test_zip_bombs_and_huge_declared_sizes_are_refused_in_bounded_memory(model, tmp_path):
    _, arrays = model
    files = _bombs(tmp_path, arrays)
    assert all(p.stat().st_size < 8 * 2**20 for p in files)
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}  # small thread buffers
    proc = subprocess.run(
        [sys.executable, "-c", LOADER, *map(str, files)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout)
    for path in files:
        outcome = report["results"][str(path)]
        assert outcome.startswith(f"ModelFileError: {path}"), outcome
    assert "MiB unpacked" in report["results"][str(files[0])]
    assert "declares shape" in report["results"][str(files[1])]
    assert report["peak"] < MAX_MODEL_BYTES + 512 * 2**20  # never near the declared gigabytes


def test_a_slow_but_solvable_equilibrium_is_not_refused(model, tmp_path):
    """Without a pole limit (the poster's setting) I - A can be as badly conditioned as
    1e15 (its root model on the sample pair) and still solvable: such a model loads."""
    _, arrays = model
    s = _first_system(arrays)
    n = arrays[f"model{s}_A"].shape[0]
    slow = np.diag([1 - 1e-13] + [0.5] * (n - 1))
    assert np.linalg.cond(np.eye(n) - slow) > 1e12
    loaded = Translator.load(_save(tmp_path / "slow.npz", _array(arrays, f"model{s}_A", slow)))
    np.testing.assert_array_equal(loaded.models_[s].system.A, slow)
