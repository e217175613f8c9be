"""Alignment of motions: planted warps on real clips, every real pair, bad input, the CLI."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from conftest import shared_file

from explorer.align.imw import WarpParams
from explorer.align.motions import align_motions
from explorer.cli.main import main
from explorer.errors import AlignmentError, SkeletonMismatchError
from explorer.formats.bvh import read_bvh
from explorer.motion.motion import Motion

XIA = [(f"xia/neutral_{c}_000.bvh", f"xia/childlike_{c}_000.bvh") for c in ("01", "13", "16", "18")]
BANDAI = [
    (f"bandai/dataset-1_{c}_normal_001.bvh", f"bandai/dataset-1_{c}_childish_001.bvh")
    for c in ("walk", "walk-back", "walk-left", "walk-right", "run", "dash", "bye", "guide")
] + [("bandai/dataset-1_walk_normal_002.bvh", "bandai/dataset-1_walk_childish_002.bvh")]


def planted_path(n_child: int, seed: int) -> np.ndarray:
    """A monotone path from 0 with steps 0, 1 and 2, in runs (a slow part, a fast part)."""
    rng = np.random.default_rng(seed)
    steps = np.ones(n_child - 1, dtype=int)
    for _ in range(6):
        start = rng.integers(5, n_child - 20)
        steps[start : start + rng.integers(4, 12)] = rng.choice([0, 2])
    return np.concatenate([[0], np.cumsum(steps)])


def matched_fraction(found, planted, positions, height) -> float:
    """Frames within one frame of the planted warp, or whose adult poses agree within 1% height."""
    close = np.abs(found - planted) <= 1
    pose_gap = np.linalg.norm(positions[found] - positions[planted], axis=2).max(axis=1)
    return float(np.mean(close | (pose_gap < 0.01 * height)))


@pytest.mark.parametrize(
    "relative", ["xia/neutral_16_000.bvh", "xia/neutral_01_000.bvh", "bandai/dataset-1_bye_normal_001.bvh"]
)
@pytest.mark.parametrize("seed", [0, 1])
def test_planted_warp_on_real_clip_is_recovered_in_shared_mode(shared_data, relative, seed):
    adult = read_bvh(shared_file(shared_data, relative)).to_motion()
    path = planted_path(adult.n_frames - 20, seed)
    path = path[path < adult.n_frames]
    path[-1] = min(path[-1], adult.n_frames - 1)
    adult = adult.frames(0, int(path[-1]) + 1)  # the adult ends where the planted path ends
    child_positions = adult.positions[path] * 0.72 + np.array([3.0, 0.0, -2.0])  # uniform scale and shift
    child = Motion(adult.skeleton.scaled(0.72), child_positions, adult.fps, name="planted child")
    result = align_motions(adult, child, warp="shared")
    assert result.converged
    steps = np.diff(path)
    assert (steps == 0).any() and (steps == 2).any()
    assert matched_fraction(result.path(), path, adult.positions, adult.height) >= 0.95


def _sample_pair():
    """The sample adult and child, the child without its arms' lead, and the true warp rounded."""
    from dataclasses import replace
    from pathlib import Path

    from explorer.samples import CHILD_BODY, CHILD_STYLE, CHILD_TIMING, jump_motion

    root = Path(__file__).resolve().parents[1] / "data_samples"
    truth = json.loads((root / "true_warp.json").read_text())
    adult = read_bvh(root / "adult_jump.bvh").to_motion()
    child = read_bvh(root / "child_jump.bvh").to_motion()
    in_phase = jump_motion(CHILD_BODY, CHILD_TIMING, replace(CHILD_STYLE, arm_shift=0.0)).to_motion()
    return adult, child, in_phase, np.asarray(truth["child_to_adult_frame"], dtype=float)


def test_generated_pair_recovers_the_true_warp():
    # the true warp is the phase correspondence of the key poses; the committed child's arms
    # swing ahead of it (CHILD_STYLE.arm_shift), which one warp for the whole body cannot follow
    adult, _, in_phase, frac = _sample_pair()
    planted = np.rint(frac).astype(int)
    result = align_motions(adult, in_phase, warp="shared")
    assert result.converged
    assert matched_fraction(result.path(), planted, adult.positions, adult.height) >= 0.95


def test_generated_pair_shows_the_arms_lead_in_the_arms_own_warps():
    from explorer.samples import CHILD_STYLE

    adult, child, in_phase, frac = _sample_pair()
    frames = np.arange(child.n_frames)
    lead = -CHILD_STYLE.arm_shift * child.fps  # child frames
    planted_lead = float(np.mean(np.interp(frames + lead, frames, frac) - frac))  # adult frames
    found, reference = align_motions(adult, child), align_motions(adult, in_phase)
    for joint in ("root", "LeftUpLeg", "Spine"):
        np.testing.assert_array_equal(found.path(joint), reference.path(joint))
    # a per-joint warp is smoothed over about 0.26 s and says nothing while the arm rests in
    # the stands, so it shows part of a 5-frame lead: 2.6 and 3.6 of 4.5 frames on the hands
    for joint in ("LeftHand", "RightHand"):
        shown = float(np.mean(found.path(joint) - reference.path(joint)))
        assert 0.5 * planted_lead < shown <= planted_lead


def test_alignments_of_a_few_joints_each_merge_into_the_full_one():
    from pathlib import Path

    from explorer.align.motions import MotionAlignment
    from explorer.align.pair import prepare_pair

    root = Path(__file__).resolve().parents[1] / "data_samples"
    adult = read_bvh(root / "adult_jump.bvh").to_motion()
    child = read_bvh(root / "child_jump.bvh").to_motion()
    pair = prepare_pair(adult, child)
    full = align_motions(adult, child, prepared=pair)
    names = list(reversed(pair.groups))  # in any order: the merge follows the pair's
    parts = [
        align_motions(adult, child, joints=names[k : k + 5], prepared=pair) for k in range(0, len(names), 5)
    ]
    merged = MotionAlignment.merge(parts)
    assert merged.group_names == full.group_names and merged.params == full.params
    for mine, theirs in zip(merged.results, full.results):
        assert np.array_equal(mine.path, theirs.path) and np.array_equal(mine.scale, theirs.scale)
    assert np.array_equal(merged.warped(), full.warped())
    with pytest.raises(AlignmentError, match="merge"):
        MotionAlignment.merge([parts[0], align_motions(adult, child, warp="shared", prepared=pair)])
    with pytest.raises(AlignmentError, match="no alignments"):
        MotionAlignment.merge([])


def test_the_head_of_an_alignment_is_its_correspondence_on_the_first_frames():
    adult, child, _, _ = _sample_pair()
    full = align_motions(adult, child)
    ta = adult.n_frames // 2
    tc = int(np.searchsorted(full.reference_path, ta)) + 3  # a few child frames past the adult's half
    head = full.head(ta, tc, (adult.frames(0, ta), child.frames(0, tc)))
    assert (head.frames_input, head.frames_output) == (ta, tc)
    assert head.prepared.source[0].n_frames == ta and head.adult.n_frames == ta and head.child.n_frames == tc
    clipped = 0
    for joint in full.group_names:
        cut = full.path(joint)[:tc]
        np.testing.assert_array_equal(head.path(joint), np.minimum(cut, ta - 1))
        clipped += int(np.sum(cut >= ta))
    assert clipped > 0  # some joints' paths reach past the adult's half: clipped to its last frame
    np.testing.assert_array_equal(head.scale(), full.scale()[:ta])
    # the warped channels follow the cut paths: a[p] u[p] + b[p] on the child's first frames
    expected = full.scale()[:ta][head.reference_path] * full.u[:ta][head.reference_path]
    expected += full.offset()[:ta][head.reference_path]
    shared = head.group_columns[head.group_names.index("root")]
    np.testing.assert_allclose(head.warped()[:, shared], expected[:, shared], atol=1e-12)
    with pytest.raises(AlignmentError, match="cannot cut"):
        full.head(adult.n_frames + 1, tc, (adult, child))


@pytest.mark.parametrize("pair", XIA + BANDAI, ids=lambda p: p[0].split("/")[-1])
@pytest.mark.parametrize("warp", ["per-joint", "shared"])
def test_every_real_pair_aligns_and_converges_without_warnings(shared_data, pair, warp):
    adult = read_bvh(shared_file(shared_data, pair[0])).to_motion()
    child = read_bvh(shared_file(shared_data, pair[1])).to_motion()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = align_motions(adult, child, warp=warp)
    assert result.converged, f"{result.iterations} rounds"
    assert result.iterations <= result.params.max_iter
    history = result.cost_history
    # both steps minimize E exactly, so E never rises (up to rounding)
    assert np.all(np.diff(history) <= 1e-9 * history[0])
    assert history[-1] < history[0]
    for name in result.group_names if warp == "per-joint" else [None]:
        path = result.path(name)
        assert path[0] == 0 and path[-1] == adult.n_frames - 1
        assert set(np.unique(np.diff(path))) <= {0, 1, 2}
    assert result.warped().shape == result.v.shape
    assert result.scale().shape == result.u.shape


def test_summary_has_the_contract_keys(shared_data):
    adult = read_bvh(shared_file(shared_data, XIA[2][0])).to_motion()
    child = read_bvh(shared_file(shared_data, XIA[2][1])).to_motion()
    per_joint = align_motions(adult, child).summary()
    for key in ("frames_input", "frames_output", "warp", "paths", "cost_history", "iterations", "converged"):
        assert key in per_joint
    assert per_joint["warp"] == "per-joint"
    assert len(per_joint["paths"]["LeftHand"]) == child.n_frames
    assert set(per_joint["joints"]["LeftHand"]["scale"]) == {"mean", "min", "max"}
    shared = align_motions(adult, child, warp="shared").summary()
    assert shared["warp"] == "shared" and len(shared["path"]) == child.n_frames
    json.dumps(per_joint), json.dumps(shared)


def test_settings_change_the_result(shared_data):
    adult = read_bvh(shared_file(shared_data, XIA[2][0])).to_motion()
    child = read_bvh(shared_file(shared_data, XIA[2][1])).to_motion()
    base = WarpParams.for_frame_rate(adult.fps)
    rigid = align_motions(adult, child, WarpParams(1e7, 1e7), warp="shared")
    loose = align_motions(adult, child, WarpParams(10.0, 10.0), warp="shared")
    # stiffer smoothness gives flatter scale curves and a higher final cost
    assert np.ptp(rigid.scale(), axis=0).max() < np.ptp(loose.scale(), axis=0).max()
    assert rigid.cost_history[-1] > loose.cost_history[-1]
    no_del = align_motions(
        adult,
        child,
        WarpParams(base.scale_smoothness, base.offset_smoothness, deletions=False),
        warp="shared",
    )
    assert 2 not in np.diff(no_del.path())


def test_bad_input(shared_data):
    adult = read_bvh(shared_file(shared_data, XIA[2][0])).to_motion()
    child = read_bvh(shared_file(shared_data, XIA[2][1])).to_motion()
    with pytest.raises(AlignmentError, match="has 1 frame"):
        align_motions(adult.frames(0, 1), child)
    positions = child.positions.copy()
    positions[40] = np.nan
    with pytest.raises(Exception, match="frame 40"):
        align_motions(adult, child.with_positions(positions))
    with pytest.raises(AlignmentError, match="trim the adult"):
        align_motions(adult, child.frames(0, 40), warp="shared")
    with pytest.raises(AlignmentError, match="allow deletions"):
        align_motions(adult, child.frames(0, 120), WarpParams(deletions=False))
    with pytest.raises(AlignmentError, match="warp must be one of"):
        align_motions(adult, child, warp="sideways")
    bandai = read_bvh(shared_file(shared_data, BANDAI[0][0])).to_motion()
    with pytest.raises(SkeletonMismatchError, match="different skeletons.*joint mapping"):
        align_motions(adult, bandai)


def test_joint_mapping_between_different_skeletons(shared_data):
    xia = read_bvh(shared_file(shared_data, XIA[0][0])).to_motion()
    bandai = read_bvh(shared_file(shared_data, BANDAI[0][1])).to_motion()
    mapping = {
        "Hips": "Hips",
        "LeftUpLeg": "UpperLeg_L",
        "LeftLeg": "LowerLeg_L",
        "LeftFoot": "Foot_L",
        "RightUpLeg": "UpperLeg_R",
        "RightLeg": "LowerLeg_R",
        "RightFoot": "Foot_R",
        "Spine1": "Chest",
        "Head": "Head",
        "LeftArm": "UpperArm_L",
        "LeftHand": "Hand_L",
        "RightArm": "UpperArm_R",
        "RightHand": "Hand_R",
    }
    from explorer.motion.resample import resample

    result = align_motions(resample(xia, 30.0), bandai, joint_map=mapping)
    assert set(result.joint_names) == set(mapping) - {"Hips"}
    assert result.converged
    with pytest.raises(SkeletonMismatchError, match="no joint named 'Nose'"):
        align_motions(xia, bandai, joint_map={"Hips": "Hips", "Nose": "Head"})


def test_cli_align_writes_json_and_plot(shared_data, tmp_path, capsys):
    out_json, out_png = tmp_path / "a.json", tmp_path / "a.png"
    adult, child = (str(shared_file(shared_data, p)) for p in XIA[3])
    code = main(
        [
            "align",
            adult,
            child,
            "--warp",
            "shared",
            "-F",
            "500",
            "-G",
            "800",
            "--max-iter",
            "30",
            "--json",
            str(out_json),
            "--plot",
            str(out_png),
        ]
    )
    assert code == 0
    doc = json.loads(out_json.read_text())
    assert doc["warp"] == "shared" and doc["frames_input"] == 79 and doc["frames_output"] == 86
    assert doc["params"]["scale_smoothness"] == 500 and doc["params"]["offset_smoothness"] == 800
    assert len(doc["path"]) == 86 and doc["path"][0] == 0 and doc["path"][-1] == 78
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "converged" in capsys.readouterr().out


def test_cli_align_on_kinect_csvs(tmp_path):
    from pathlib import Path

    samples = Path(__file__).resolve().parents[1] / "data_samples"
    csvs = sorted(samples.glob("POSE-90[12]_*.csv"))
    assert len(csvs) == 2
    out = tmp_path / "k.json"
    assert main(["align", str(csvs[0]), str(csvs[1]), "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["warp"] == "per-joint" and "HandLeft" in doc["paths"]


def test_cli_align_bad_file_is_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT x\n{\n")
    assert main(["align", str(bad), str(bad)]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "bad.bvh" in err and "truncated" in err
