"""The command line: info, convert, fit, translate, evaluate and demo, with one-line errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import shared_file

from explorer.cli.main import main
from explorer.formats.bvh import BvhData, read_bvh, write_bvh
from explorer.formats.kinect import read_kinect_csv
from explorer.motion.skeleton import Skeleton

SAMPLES = Path(__file__).resolve().parents[1] / "data_samples"
ADULT, CHILD, ADULT2 = (str(SAMPLES / f"{n}_jump.bvh") for n in ("adult", "child", "adult2"))
CSV = {p.name.split("_")[0]: str(p) for p in SAMPLES.glob("POSE-*.csv")}


def one_line_error(capsys, *names: str) -> str:
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0, err
    assert "Traceback" not in err
    for name in names:
        assert name in err
    return err


def test_info_on_bvh_and_kinect(capsys):
    assert main(["info", ADULT]) == 0
    out = capsys.readouterr().out
    assert "31 joints, 96 channels, 7 End Sites" in out and "at 60 fps" in out
    assert main(["info", CSV["POSE-902"], "--json"]) == 0
    facts = json.loads(capsys.readouterr().out)
    assert facts["format"] == "kinect-csv" and facts["joints"] == 20
    assert facts["participant"] == "902" and facts["motion_name"] == "Jump as high as you can"
    assert facts["dropouts_repaired"] == 0


def test_convert_bvh_to_bvh_is_lossless(tmp_path, capsys):
    out = tmp_path / "copy.bvh"
    assert main(["convert", ADULT, str(out)]) == 0
    np.testing.assert_allclose(read_bvh(out).values, read_bvh(ADULT).values, atol=1e-9)


@pytest.mark.parametrize("rig", ["xia/neutral_16_000.bvh", "bandai/dataset-1_bye_normal_001.bvh"])
def test_convert_bvh_to_kinect_and_back(shared_data, tmp_path, rig):
    source = shared_file(shared_data, rig)
    csv = tmp_path / "POSE-700_01-test-1500000000000.csv"
    assert main(["convert", str(source), str(csv)]) == 0
    recording = read_kinect_csv(csv)
    assert recording.motion.skeleton.n_joints == 20
    assert 1.2 < recording.motion.height < 2.0
    back = tmp_path / "back.bvh"
    assert main(["convert", str(csv), str(back), "--skeleton", str(source)]) == 0
    data = read_bvh(back)
    assert data.skeleton.same_structure(read_bvh(source).skeleton)
    motion = data.to_motion()
    # the head stays above the hips, on the template's scale
    hip, head = motion.skeleton.hip_index, motion.skeleton.index("Head")
    assert np.all(motion.positions[:, head, 1] > motion.positions[:, hip, 1])


def test_convert_errors_are_one_line(tmp_path, capsys):
    assert main(["convert", CSV["POSE-901"], str(tmp_path / "x.bvh")]) == 1
    one_line_error(capsys, "--skeleton")
    assert main(["convert", ADULT, str(tmp_path / "x.fbx")]) == 1
    one_line_error(capsys, "x.fbx", "unknown format")
    assert main(["convert", str(tmp_path / "missing.bvh"), str(tmp_path / "y.bvh")]) == 1
    one_line_error(capsys, "missing.bvh", "no such file")
    assert main(["info", str(tmp_path / "notes.txt")]) == 1
    one_line_error(capsys, "notes.txt")


def _unreadable_rewrites(folder: Path) -> dict[str, tuple[Path, str]]:
    """BVH files that read but that ``explorer info`` refuses, with the problem it names."""
    text = Path(ADULT).read_text()
    collapsed = folder / "collapsed.bvh"
    flat = ("OFFSET 0 0 0" if ln.strip().startswith("OFFSET") else ln for ln in text.splitlines())
    collapsed.write_text("\n".join(flat) + "\n")
    no_frames = folder / "no_frames.bvh"
    no_frames.write_text(text[: text.index("MOTION")] + "MOTION\nFrames: 0\nFrame Time: 0.0166667\n")
    legless = folder / "legless.bvh"  # no left and right hips: no up axis
    legless.write_text(
        "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 0\n JOINT Spine\n {\n  OFFSET 0 10 0\n"
        "  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 10 0\n  }\n }\n}\n"
        "MOTION\nFrames: 1\nFrame Time: 0.0333333\n0 0 0\n"
    )
    return {
        "collapsed": (collapsed, "the skeleton has no extent"),
        "no frames": (no_frames, "has no frames (Frames: 0)"),
        "legless": (legless, "cannot tell the up axis"),
    }


@pytest.mark.parametrize(
    "case, template",
    # retargeted onto a template, a legless input is written on the template's rig (which info reads)
    [("collapsed", None), ("collapsed", CHILD), ("no frames", None), ("no frames", CHILD), ("legless", None)],
)
def test_convert_refuses_what_info_refuses_and_writes_nothing(tmp_path, capsys, case, template):
    source, problem = _unreadable_rewrites(tmp_path)[case]
    assert main(["info", str(source)]) == 1
    refused = one_line_error(capsys, str(source), problem)
    out = tmp_path / "out"
    out.mkdir()
    target = out / "rewritten.bvh"
    extra = [] if template is None else ["--skeleton", template]
    assert main(["convert", str(source), str(target), *extra]) == 1
    message = one_line_error(capsys, str(source), problem)
    assert message.removeprefix("explorer convert: ") == refused.removeprefix("explorer info: ")
    assert list(out.iterdir()) == []


def test_fit_translate_evaluate_on_the_samples(tmp_path, capsys):
    model = tmp_path / "model.npz"
    assert main(["fit", "--pair", ADULT, CHILD, "-o", str(model), "--quiet"]) == 0
    assert "wrote" in capsys.readouterr().out
    out = tmp_path / "childlike.bvh"
    assert main(["translate", str(model), ADULT2, "-o", str(out)]) == 0
    translated = read_bvh(out).to_motion()
    assert translated.skeleton.same_structure(read_bvh(CHILD).skeleton)
    assert main(["translate", str(model), ADULT2, "-o", str(tmp_path / "ref.bvh"), "--timing", "reference",
                 "--reference", CHILD]) == 0  # fmt: skip
    assert read_bvh(tmp_path / "ref.bvh").n_frames == read_bvh(CHILD).n_frames
    report = tmp_path / "eval.json"
    capsys.readouterr()
    assert (
        main(["evaluate", str(out), CHILD, "--input", ADULT2, "--train", ADULT, CHILD, "--json", str(report)])
        == 0
    )
    doc = json.loads(report.read_text())
    for method in ("translated", "identity", "scaling", "statsmap"):
        assert {"error", "duration_ratio", "jitter"} <= set(doc[method])
    assert doc["translated"]["error"] < doc["identity"]["error"]


def test_fit_and_translate_kinect_csvs(tmp_path, capsys):
    model = tmp_path / "kinect.npz"
    assert main(["fit", "--pair", CSV["POSE-901"], CSV["POSE-902"], "-o", str(model), "--quiet"]) == 0
    out_csv = tmp_path / "POSE-999_01-Jump-1500000000000.csv"
    assert main(["translate", str(model), CSV["POSE-903"], "-o", str(out_csv)]) == 0
    assert read_kinect_csv(out_csv).motion.n_frames > 10
    assert main(["translate", str(model), CSV["POSE-903"], "-o", str(tmp_path / "k.bvh")]) == 1
    one_line_error(capsys, "--skeleton")
    assert (
        main(["translate", str(model), CSV["POSE-903"], "-o", str(tmp_path / "k.bvh"), "--skeleton", ADULT])
        == 0
    )


def test_fit_errors(tmp_path, capsys, shared_data):
    data = read_bvh(shared_file(shared_data, "bandai/dataset-1_bye_normal_001.bvh"))
    sk = data.skeleton  # pairs on different rigs train together (issue 12), unless a rig cannot be mapped
    names = tuple(f"j{k}" for k in range(sk.n_joints))
    odd = Skeleton(names, sk.parents, sk.offsets, sk.channels, sk.end_sites)
    bandai = tmp_path / "odd.bvh"
    write_bvh(bandai, BvhData(odd, data.values, data.frame_time))
    assert main(["fit", "--pair", ADULT, str(bandai), "-o", str(tmp_path / "m.npz"), "--quiet"]) == 1
    one_line_error(capsys, "pair 0")
    assert (
        main(["fit", "--pair", ADULT, CHILD, "--order", "40", "-o", str(tmp_path / "m.npz"), "--quiet"]) == 1
    )
    one_line_error(capsys, "repeat=")
    bogus = tmp_path / "bogus.npz"
    bogus.write_bytes(b"PK\x03\x04 not really")
    assert main(["translate", str(bogus), ADULT2, "-o", str(tmp_path / "o.bvh")]) == 1
    one_line_error(capsys, "bogus.npz")
    assert not (tmp_path / "o.bvh").exists()


def test_demo_runs_and_writes_its_outputs(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    for method in ("translated", "identity", "scaling", "statsmap"):
        assert method in out
    assert "  identity: the adult input unchanged\n" in out
    assert "  statsmap: per-channel mean and deviation of the child over those of the adult" in out
    assert read_bvh(tmp_path / "adult2_childlike.bvh").n_frames > 10
    doc = json.loads((tmp_path / "evaluation.json").read_text())
    translated, identity, statsmap = (doc[k] for k in ("translated", "identity", "statsmap"))
    # the adult's second take of the trained jump: the sample child's arms lead its legs
    # (CHILD_STYLE.arm_shift), which the models follow and a static map cannot (measured
    # 0.73 x statistics mapping, duration 1.062 of the child's, no skate against 0.023)
    assert translated["error"] <= 0.8 * statsmap["error"]
    assert translated["error"] < identity["error"]
    assert abs(translated["duration_ratio"] - 1.0) <= 0.1
    assert translated["skate"] <= identity["skate"]
