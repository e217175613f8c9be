"""Outputs never destroy an input or a special file; the atomic writer leaves no temp file.

Every command that writes is run with an output that is one of its inputs (by name, by
symbolic link, by hard link) and with special files as outputs: each must exit 1 with
one line naming the output, before any work, leaving every file as it was. The atomic
writer is killed mid-write (SIGTERM, SIGKILL), raced by 4 processes, and made to fail
with a real write error (a file-size limit), in subprocesses.
"""

from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from explorer.cli.main import main
from explorer.errors import OutputError
from explorer.formats.atomic import atomic_write, remove_stale_temporaries
from explorer.formats.bvh import read_bvh, write_bvh
from explorer.formats.output_paths import check_output_path, check_outputs

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "data_samples"


def digest(path: Path) -> tuple[str, int]:
    return hashlib.sha256(path.read_bytes()).hexdigest(), path.stat().st_mtime_ns


def temporaries(folder: Path) -> list[Path]:
    return sorted(p for p in folder.iterdir() if p.name.startswith(".") and p.name.endswith(".tmp"))


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    """Copies of the sample pair and a model fitted on it, in a folder of their own."""
    folder = tmp_path_factory.mktemp("inputs")
    out = {}
    for key in ("adult", "child", "adult2"):
        out[key] = folder / f"{key}.bvh"
        out[key].write_bytes((SAMPLES / f"{key}_jump.bvh").read_bytes())
    out["model"] = folder / "model.npz"
    assert (
        main(["fit", "--pair", str(out["adult"]), str(out["child"]), "-o", str(out["model"]), "--quiet"]) == 0
    )
    return out


def one_line_error(capsys, *names: str) -> str:
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "Traceback" not in err, err
    for name in names:
        assert name in err, err
    return err


# ---------------------------------------------------------------- the check itself
def test_check_refuses_inputs_links_and_special_files(tmp_path):
    source = tmp_path / "in.bvh"
    source.write_text("x")
    with pytest.raises(OutputError, match="is the input"):
        check_output_path(source, [source])
    with pytest.raises(OutputError, match="is the input"):
        check_output_path(tmp_path / "sub" / ".." / "in.bvh", [source])
    link = tmp_path / "link.bvh"
    link.symlink_to(source)
    with pytest.raises(OutputError, match="link.bvh: the output is the input .*through a link"):
        check_output_path(link, [source])
    hard = tmp_path / "hard.bvh"
    os.link(source, hard)
    with pytest.raises(OutputError, match="hard.bvh: the output is the input"):
        check_output_path(hard, [source])
    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)
    with pytest.raises(OutputError, match="pipe.json: is a FIFO"):
        check_output_path(fifo)
    with pytest.raises(OutputError, match="/dev/null: is a character device"):
        check_output_path("/dev/null")
    with pytest.raises(OutputError, match="is a folder"):
        check_output_path(tmp_path)
    dangling = tmp_path / "dangling.bvh"
    dangling.symlink_to(tmp_path / "nowhere.bvh")
    with pytest.raises(
        OutputError, match="dangling.bvh: is a symbolic link to .*nowhere.bvh, which does not"
    ):
        check_output_path(dangling)
    with pytest.raises(OutputError, match="its folder .*in.bvh is a file"):
        check_output_path(source / "out.bvh")
    with pytest.raises(OutputError, match="is also the output .*a.json"):
        check_outputs([tmp_path / "a.json", None, tmp_path / "x" / ".." / "a.json"], [source])
    # fine: new files, files inside an input folder, outputs that are no input
    assert check_outputs([tmp_path / "new.bvh", None], [source, None, tmp_path]) == [tmp_path / "new.bvh"]
    assert source.read_text() == "x"


def test_duplicate_message_names_the_second_output(tmp_path):
    (tmp_path / "a.json").write_text("{}")
    (tmp_path / "b.json").symlink_to(tmp_path / "a.json")
    with pytest.raises(OutputError, match=r"b\.json: is also the output .*a\.json"):
        check_outputs([tmp_path / "a.json", tmp_path / "b.json"])


def test_a_link_to_a_regular_file_is_followed_and_stays_a_link(tmp_path):
    real = tmp_path / "real.json"
    real.write_text("old")
    os.chmod(real, 0o640)
    link = tmp_path / "link.json"
    link.symlink_to(real)
    with atomic_write(link) as fh:
        fh.write("new")
    assert link.is_symlink() and real.read_text() == "new"
    assert real.stat().st_mode & 0o777 == 0o640
    assert temporaries(tmp_path) == []


def test_the_writer_refuses_special_files_by_itself(tmp_path):
    fifo = tmp_path / "pipe.bvh"
    os.mkfifo(fifo)
    data = read_bvh(SAMPLES / "adult_jump.bvh")
    with pytest.raises(OutputError, match="pipe.bvh: is a FIFO"):
        write_bvh(fifo, data)
    assert fifo.is_fifo() and temporaries(tmp_path) == []


# ---------------------------------------------------------------- every command
def _command_lines(f: dict[str, Path], tmp: Path) -> list[tuple[list[str], Path]]:
    """(argv, the output that is an input) for every command that writes."""
    a, c, a2, m = (str(f[k]) for k in ("adult", "child", "adult2", "model"))
    return [
        (["convert", a, a], f["adult"]),
        (["translate", m, a2, "-o", a2], f["adult2"]),
        (["translate", m, a2, "-o", m], f["model"]),
        (["translate", m, a2, "-o", c, "--timing", "reference", "--reference", c], f["child"]),
        (["translate", m, a2, "-o", a, "--skeleton", a], f["adult"]),
        (["fit", "--pair", a, c, "-o", c, "--quiet"], f["child"]),
        (["fit", "--pair", a, c, "--pair", a2, c, "-o", a2, "--quiet"], f["adult2"]),
        (["align", a, c, "--json", c], f["child"]),
        (["align", a, c, "--plot", a], f["adult"]),
        (["evaluate", a2, c, "--input", a, "--json", a], f["adult"]),
        (["evaluate", a2, c, "--input", a, "--train", a2, c, "--json", a2], f["adult2"]),
        (["render", a, c, "-o", c], f["child"]),
        (["render", a, "--gif", a], f["adult"]),
        (["view", a, c, "--screenshot", c], f["child"]),
    ]


def test_no_command_overwrites_an_input(files, tmp_path, capsys):
    before = {k: digest(p) for k, p in files.items()}
    for argv, victim in _command_lines(files, tmp_path):
        assert main(argv) == 1, argv
        one_line_error(capsys, str(victim), "is the input")
    # through a symbolic link and a hard link to an input
    link = tmp_path / "link.bvh"
    link.symlink_to(files["child"])
    hard = tmp_path / "hard.bvh"
    os.link(files["adult"], hard)
    for argv, shown in (
        (["align", str(files["adult"]), str(files["child"]), "--json", str(link)], link),
        (["translate", str(files["model"]), str(files["adult2"]), "-o", str(link), "--reference",
          str(files["child"]), "--timing", "reference"], link),
        (["fit", "--pair", str(files["adult"]), str(files["child"]), "-o", str(hard), "--quiet"], hard),
    ):  # fmt: skip
        assert main(argv) == 1, argv
        one_line_error(capsys, str(shown), "is the input")
    assert {k: digest(p) for k, p in files.items()} == before
    assert link.is_symlink()


def test_demo_refuses_a_sample_as_output_and_a_file_as_folder(tmp_path, capsys):
    samples = tmp_path / "samples"
    samples.mkdir()
    for name in ("adult_jump", "child_jump", "adult2_jump"):
        (samples / f"{name}.bvh").write_bytes((SAMPLES / f"{name}.bvh").read_bytes())
    out = tmp_path / "out"
    out.mkdir()
    (out / "adult2_childlike.bvh").symlink_to(samples / "adult2_jump.bvh")
    before = digest(samples / "adult2_jump.bvh")
    assert main(["demo", "--out", str(out), "--samples", str(samples)]) == 1
    one_line_error(capsys, "adult2_childlike.bvh", "is the input")
    assert digest(samples / "adult2_jump.bvh") == before and not (out / "translator.npz").exists()
    a_file = tmp_path / "file"
    a_file.write_text("keep")
    assert main(["demo", "--out", str(a_file)]) == 1
    one_line_error(capsys, "file", "not a folder")
    assert a_file.read_text() == "keep"


def _make_special(path: Path, kind: str) -> Path:
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "devnull":
        return Path("/dev/null")
    elif kind == "folder":
        path.mkdir()
    else:
        path.symlink_to(path.with_name("missing" + path.suffix))
    return path


@pytest.mark.parametrize("kind", ["fifo", "devnull", "folder", "dangling"])
def test_special_files_are_refused_as_outputs(files, tmp_path, capsys, kind):
    a, c, m = str(files["adult"]), str(files["child"]), str(files["model"])
    for argv, suffix in (
        (["align", a, c, "--json"], ".json"),
        (["convert", a], ".bvh"),
        (["translate", m, a, "-o"], ".bvh"),
        (["fit", "--pair", a, c, "--quiet", "-o"], ".npz"),
        (["evaluate", a, c, "--input", a, "--json"], ".json"),
    ):
        target = _make_special(tmp_path / f"{argv[0]}{suffix}", kind)
        assert main([*argv, str(target)]) == 1, argv
        one_line_error(capsys, str(target))
        if kind == "fifo":
            assert target.is_fifo()
        elif kind == "devnull":
            assert target.is_char_device()
        elif kind == "folder":
            assert target.is_dir() and not any(target.iterdir())
        else:
            assert target.is_symlink() and not target.exists()
    assert temporaries(tmp_path) == []


# ---------------------------------------------------------------- the atomic writer
def test_an_exception_or_interrupt_inside_the_write_leaves_the_old_file(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    for exc in (RuntimeError("boom"), KeyboardInterrupt()):
        with pytest.raises(type(exc)):
            with atomic_write(target) as fh:
                fh.write("half")
                raise exc
        assert target.read_text() == "old" and temporaries(tmp_path) == []


WRITER = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    from explorer.formats.atomic import atomic_write, install_cleanup_handlers
    install_cleanup_handlers()
    target, flag = Path(sys.argv[1]), Path(sys.argv[2])
    with atomic_write(target) as fh:
        fh.write("partial " * 100000)
        fh.flush()
        flag.write_text("writing")
        time.sleep(60)
        fh.write("never")
    """
)


def _start_writer(tmp_path: Path, target: Path) -> tuple[subprocess.Popen, Path]:
    flag = tmp_path / f"flag{time.monotonic_ns()}"
    proc = subprocess.Popen([sys.executable, "-c", WRITER, str(target), str(flag)], cwd=ROOT)
    deadline = time.monotonic() + 60
    while not flag.exists():
        assert proc.poll() is None, "the writer died before writing"
        assert time.monotonic() < deadline, "the writer did not start"
        time.sleep(0.02)
    return proc, flag


@pytest.mark.parametrize("had_file", [True, False])
def test_sigterm_mid_write_removes_the_temporary_file(tmp_path, had_file):
    target = tmp_path / "out.txt"
    if had_file:
        target.write_text("old")
    proc, _ = _start_writer(tmp_path, target)
    assert len(temporaries(tmp_path)) == 1
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(30) == -signal.SIGTERM
    assert temporaries(tmp_path) == []
    assert (target.read_text() == "old") if had_file else not target.exists()


NOHUP_WRITER = textwrap.dedent(
    """
    import signal, sys, time
    from pathlib import Path
    signal.signal(signal.SIGHUP, signal.SIG_IGN)  # as under nohup
    from explorer.formats.atomic import atomic_write, install_cleanup_handlers
    install_cleanup_handlers()
    target, flag, go = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3])
    with atomic_write(target) as fh:
        fh.write("complete")
        flag.write_text("writing")
        while not go.exists():
            time.sleep(0.02)
    """
)


def test_an_ignored_sighup_does_not_disturb_the_write(tmp_path):
    target, flag, go = tmp_path / "out.txt", tmp_path / "flag", tmp_path / "go"
    proc = subprocess.Popen([sys.executable, "-c", NOHUP_WRITER, str(target), str(flag), str(go)], cwd=ROOT)
    deadline = time.monotonic() + 60
    while not flag.exists():
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.02)
    proc.send_signal(signal.SIGHUP)
    time.sleep(0.2)
    go.write_text("")
    assert proc.wait(30) == 0
    assert target.read_text() == "complete" and temporaries(tmp_path) == []


def test_sigkill_mid_write_leaves_the_old_file_and_the_next_write_cleans_up(tmp_path):
    target = tmp_path / "out.bvh"
    data = read_bvh(SAMPLES / "adult_jump.bvh")
    write_bvh(target, data)
    before = target.read_bytes()
    proc, _ = _start_writer(tmp_path, target)
    proc.kill()
    assert proc.wait(30) == -signal.SIGKILL
    stale = temporaries(tmp_path)
    assert len(stale) == 1 and stale[0].stat().st_size > 0
    assert target.read_bytes() == before  # the old file, complete
    # the next write (another process) removes it, and leaves a live writer's file alone
    live, _ = _start_writer(tmp_path, target)
    try:
        (survivor,) = temporaries(tmp_path)
        assert survivor != stale[0] and f".{live.pid}." in survivor.name
        assert remove_stale_temporaries(target) == []
        write_bvh(target, data)  # a write beside the live writer works
        np.testing.assert_array_equal(read_bvh(target).values, data.values)
        assert temporaries(tmp_path) == [survivor]
    finally:
        live.kill()
        live.wait(30)
    write_bvh(target, data)  # and cleans what the second killed writer left
    assert temporaries(tmp_path) == []
    np.testing.assert_array_equal(read_bvh(target).values, data.values)


@pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="needs /proc to see a zombie")
def test_a_writer_that_exited_unreaped_counts_as_gone_and_a_live_one_does_not(tmp_path):
    """A killed batch's workers are zombies until their new parent reaps them (in a container
    whose first process reaps nothing: for good). Known answer: a child that has exited but
    is not reaped (a zombie), and one that still runs; the zombie's temporary file is removed,
    the live one's kept."""
    target = tmp_path / "out.bvh"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])  # never waited for: a zombie
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        deadline = time.monotonic() + 30
        while b") Z" not in Path(f"/proc/{dead.pid}/stat").read_bytes():
            assert time.monotonic() < deadline
            time.sleep(0.01)
        files = {p.pid: tmp_path / f".out.bvh.{p.pid}.abcd1234.tmp" for p in (dead, live)}
        for path in files.values():
            path.write_text("partial")
        assert remove_stale_temporaries(target) == [files[dead.pid]]
        assert temporaries(tmp_path) == [files[live.pid]]
    finally:
        live.kill()
        live.wait(30)
        dead.wait(30)


CONCURRENT = textwrap.dedent(
    """
    import sys
    from dataclasses import replace
    from explorer.formats.bvh import read_bvh, write_bvh
    data = read_bvh(sys.argv[2])
    k = int(sys.argv[3])
    mine = replace(data, values=data.values + k)
    for _ in range(15):
        write_bvh(sys.argv[1], mine)
    """
)


def test_four_concurrent_writers_leave_one_complete_file(tmp_path):
    target = tmp_path / "shared.bvh"
    source = SAMPLES / "adult_jump.bvh"
    procs = [
        subprocess.Popen([sys.executable, "-c", CONCURRENT, str(target), str(source), str(k)], cwd=ROOT)
        for k in range(4)
    ]
    assert [p.wait(120) for p in procs] == [0, 0, 0, 0]
    values = read_bvh(target).values
    original = read_bvh(source).values
    offsets = [k for k in range(4) if np.array_equal(values, original + k)]
    assert len(offsets) == 1  # one writer's file, whole
    assert temporaries(tmp_path) == []


FSIZE = textwrap.dedent(
    """
    import resource, signal, sys
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))
    from explorer.cli.main import main
    sys.exit(main(["convert", sys.argv[1], sys.argv[2]]))
    """
)


def test_a_write_error_names_the_output_not_the_temporary_file(tmp_path):
    target = tmp_path / "big.bvh"
    target.write_text("old")
    proc = subprocess.run(
        [sys.executable, "-c", FSIZE, str(SAMPLES / "adult_jump.bvh"), str(target)],
        cwd=ROOT, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 1, proc.stderr
    err = proc.stderr.strip()
    assert err.count("\n") == 0 and "Traceback" not in err, err
    assert f"{target}: cannot write the output: File too large" in err
    assert ".tmp" not in err
    assert target.read_text() == "old" and temporaries(tmp_path) == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_folder_names_the_output(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        with pytest.raises(OutputError, match="out.txt: cannot write the output: Permission denied"):
            with atomic_write(folder / "out.txt") as fh:
                fh.write("x")
    finally:
        folder.chmod(0o755)


def test_a_failing_rename_names_the_output(tmp_path, monkeypatch):
    import errno

    target = tmp_path / "out.txt"

    def refuse(src, dst):
        raise OSError(errno.EROFS, "Read-only file system", src, None, dst)

    monkeypatch.setattr(os, "replace", refuse)
    with pytest.raises(
        OutputError, match=r"out\.txt: cannot write the output: Read-only file system"
    ) as info:
        with atomic_write(target) as fh:
            fh.write("x")
    assert ".tmp" not in str(info.value)
    assert temporaries(tmp_path) == [] and not target.exists()
