"""BVH reading, forward kinematics, writing and malformed input."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import shared_file
from scipy.spatial.transform import Rotation

from explorer.errors import FormatError
from explorer.formats.bvh import format_bvh, parse_bvh, read_bvh, write_bvh

SMALL = """HIERARCHY
ROOT hip
{
\tOFFSET 0 0 0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\tJOINT knee
\t{
\t\tOFFSET 0 -2 0
\t\tCHANNELS 3 Xrotation Yrotation Zrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 -1 0
\t\t}
\t}
}
MOTION
Frames: 2
Frame Time: 0.5
1 2 3 0 0 0 90 0 0
0 0 0 90 0 0 0 0 0
"""


def reference_position(data, joint: int, frame: int) -> np.ndarray:
    """World position of one joint computed here, with scipy, joint chain by chain."""
    sk = data.skeleton
    chain = []
    j = joint
    while j >= 0:
        chain.append(j)
        j = int(sk.parents[j])
    chain.reverse()
    starts = np.cumsum([0] + [len(c) for c in sk.channels])
    rotation = Rotation.identity()
    position = np.zeros(3)
    for j in chain:
        values = data.values[frame, starts[j] : starts[j + 1]]
        translation = np.array(sk.offsets[j], dtype=float)
        letters, angles = "", []
        for name, value in zip(sk.channels[j], values):
            if name.endswith("position"):
                translation["XYZ".index(name[0])] = value
            else:
                letters += name[0]
                angles.append(value)
        position = position + rotation.apply(translation)
        if letters:
            rotation = rotation * Rotation.from_euler(letters, angles, degrees=True)
    return position


def all_shared_bvh(shared_data):
    return sorted(shared_data.glob("*/*.bvh"))


def test_forward_kinematics_matches_scipy_on_every_shared_file(shared_data):
    files = all_shared_bvh(shared_data)
    assert len(files) >= 30
    rng = np.random.default_rng(0)
    for path in files:
        data = read_bvh(path)
        motion = data.to_motion()
        assert motion.positions.shape == (data.n_frames, data.skeleton.n_joints, 3)
        joints = rng.choice(data.skeleton.n_joints, size=min(5, data.skeleton.n_joints), replace=False)
        frames = rng.choice(data.n_frames, size=min(3, data.n_frames), replace=False)
        for j in joints:
            for t in frames:
                expected = reference_position(data, int(j), int(t))
                np.testing.assert_allclose(
                    motion.positions[t, j],
                    expected,
                    atol=1e-9 * motion.height,
                    err_msg=f"{path.name} {j} {t}",
                )


def test_small_file_by_hand():
    data = parse_bvh(SMALL)
    pos = data.to_motion().positions
    # frame 0: root at (1, 2, 3) rotated 90 deg about Y: knee offset (0, -2, 0) unchanged
    np.testing.assert_allclose(pos[0], [[1, 2, 3], [1, 0, 3]], atol=1e-12)
    # frame 1: root rotated 90 deg about Z: (0, -2, 0) -> (2, 0, 0)
    np.testing.assert_allclose(pos[1], [[0, 0, 0], [2, 0, 0]], atol=1e-12)
    assert data.skeleton.end_sites[0].offset == (0.0, -1.0, 0.0)
    assert data.fps == 2.0


@pytest.mark.parametrize(
    "relative",
    ["xia/neutral_16_000.bvh", "bandai/dataset-1_bye_normal_001.bvh", "cmu/01_01_v01_mblab.bvh"],
)
def test_read_write_read_is_lossless(shared_data, tmp_path, relative):
    source = shared_file(shared_data, relative)
    before = source.read_bytes()
    data = read_bvh(source)
    out = tmp_path / "copy.bvh"
    write_bvh(out, data)
    again = read_bvh(out)
    assert source.read_bytes() == before, "the input file must never be modified"
    assert again.skeleton.names == data.skeleton.names
    assert again.skeleton.channels == data.skeleton.channels
    np.testing.assert_array_equal(again.skeleton.parents, data.skeleton.parents)
    np.testing.assert_allclose(again.skeleton.offsets, data.skeleton.offsets, atol=1e-9)
    assert [(s.parent, s.offset) for s in again.skeleton.end_sites] == [
        (s.parent, s.offset) for s in data.skeleton.end_sites
    ]
    assert again.frame_time == data.frame_time
    np.testing.assert_allclose(again.values, data.values, atol=1e-6, rtol=0)
    # and the text is stable: writing the re-read data gives the same bytes
    assert format_bvh(again) == format_bvh(data)


def test_write_is_atomic_on_failure(tmp_path):
    data = parse_bvh(SMALL)
    out = tmp_path / "out.bvh"
    out.write_text("previous content")

    class Boom(Exception):
        pass

    from explorer.formats import atomic

    with pytest.raises(Boom), atomic.atomic_write(out) as handle:
        handle.write(format_bvh(data))
        raise Boom
    assert out.read_text() == "previous content"
    assert list(tmp_path.iterdir()) == [out]


def _broken(text: str, tmp_path, name="bad.bvh"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda s: s[: s.index("1 2 3 0")], r"truncated: header says 2 frames, found 0"),
        (lambda s: s.replace("1 2 3 0 0 0 90 0 0", "1 2 3 0 0 0 90 0"), r"line 19: frame has 8 values"),
        (
            lambda s: s.replace("1 2 3 0 0 0 90 0 0", "1 2 3 0 zero 0 90 0 0"),
            r"line 19: value 'zero' is not a number",
        ),
        (lambda s: "", r"file is empty"),
        (lambda s: "   \n\n", r"file is empty"),
        (
            lambda s: s.replace("CHANNELS 3", "CHANNELS 4"),
            r"line 9: joint knee declares 4 channels but lists 3",
        ),
        (
            lambda s: s.replace("Xrotation Yrotation Zrotation", "Xrotation Yrotation Wrotation"),
            r"unknown channel",
        ),
        (lambda s: s[: s.index("MOTION")], r"file ends early \(truncated\?\) while expecting MOTION"),
        (lambda s: s[: s.index("\t\tEnd Site")], r"truncated"),
        (lambda s: s.replace("Frame Time: 0.5", "Frame Time: 0"), r"frame time must be positive"),
        (lambda s: s.replace("Frames: 2", "Frames: two"), r"frame count is not a whole number"),
        (lambda s: s.replace("HIERARCHY", "HELLO"), r"not a BVH file"),
        (lambda s: s.replace("OFFSET 0 -2 0", "OFFSET 0 -2"), r"line 8: OFFSET needs 3 numbers, found 2"),
        (lambda s: s + "0 0 0 0 0 0 0 0 0\n", r"header says 2 frames, found 3 frame lines"),
        (lambda s: s.replace("1 2 3 0 0 0 90 0 0", "1 2 3 0 nan 0 90 0 0"), r"NaN or infinite"),
    ],
)
def test_malformed_bvh_names_file_and_problem(tmp_path, mutate, message):
    path = _broken(mutate(SMALL), tmp_path)
    with pytest.raises(FormatError, match=message) as info:
        read_bvh(path)
    assert str(path) in str(info.value)


def test_missing_and_binary_files(tmp_path):
    with pytest.raises(FormatError, match=r"nope\.bvh: no such file"):
        read_bvh(tmp_path / "nope.bvh")
    binary = tmp_path / "binary.bvh"
    binary.write_bytes(b"\xff\xfe\x00\x01" * 10)
    with pytest.raises(FormatError, match="not a text file"):
        read_bvh(binary)
    with pytest.raises(FormatError, match="is a folder"):
        read_bvh(tmp_path)


def test_truncated_real_file(shared_data, tmp_path):
    source = shared_file(shared_data, "xia/childlike_16_000.bvh")
    text = source.read_text()
    cut = text[: int(len(text) * 0.7)]
    cut = cut[: cut.rindex("\n")]  # cut at a line end: a whole frame is missing
    path = _broken(cut, tmp_path, "childlike_cut.bvh")
    with pytest.raises(FormatError, match=r"childlike_cut\.bvh: file is truncated: header says 152 frames"):
        read_bvh(path)
