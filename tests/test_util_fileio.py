"""Atomic writes: modes kept, read-only files refused, stale temporaries removed, folders as one set."""
import os
import signal
import subprocess
import sys

import pytest

from thrustvec_opt.util import fileio
from thrustvec_opt.util.fileio import OutputPathError


def test_atomic_replace_keeps_an_existing_files_mode(tmp_path):
    target = tmp_path / "f.csv"
    target.write_text("old")
    os.chmod(target, 0o640)
    fileio.atomic_write_text(target, "new")
    assert target.read_text() == "new"
    assert os.stat(target).st_mode & 0o777 == 0o640


def test_atomic_write_refuses_to_replace_a_read_only_file(tmp_path):
    target = tmp_path / "f.csv"
    target.write_text("old")
    os.chmod(target, 0o444)
    with pytest.raises(OutputPathError, match=r"read-only \(mode 0o444\)"):
        fileio.atomic_write_text(target, "new")
    assert target.read_text() == "old"
    assert not list(tmp_path.glob(".*.tmp"))


def test_check_writable_refuses_folders_files_as_parents_and_read_only_files(tmp_path):
    (tmp_path / "d").mkdir()
    with pytest.raises(OutputPathError, match="is an existing folder"):
        fileio.check_writable(tmp_path / "d")
    (tmp_path / "f").write_text("x")
    with pytest.raises(OutputPathError, match="is a file, not a folder"):
        fileio.check_writable(tmp_path / "f" / "out.csv")
    with pytest.raises(OutputPathError, match="is an existing file, not a folder"):
        fileio.check_writable(tmp_path / "f", directory=True)
    os.chmod(tmp_path / "f", 0o444)
    with pytest.raises(OutputPathError, match="read-only"):
        fileio.check_writable(tmp_path / "f")
    # fine: a new file in a folder still to be created, an existing folder; nothing is created
    assert fileio.check_writable(tmp_path / "new" / "deeper" / "out.csv")
    assert fileio.check_writable(tmp_path / "d", directory=True)
    assert not (tmp_path / "new").exists()


def test_next_write_removes_stale_temporaries_of_a_killed_writer(tmp_path):
    target = tmp_path / "sp.json"
    # a writer killed with SIGKILL while its temporary is open
    code = ("import sys, time; from thrustvec_opt.util import fileio\n"
            "with fileio.atomic_write(sys.argv[1]) as fh:\n"
            "    fh.write('partial'); fh.flush(); print('open', flush=True); time.sleep(60)\n")
    proc = subprocess.Popen([sys.executable, "-c", code, str(target)], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "open"
        assert len(list(tmp_path.glob(".sp.json.*.tmp"))) == 1
        # a live writer's temporary is not touched by another writer of the same target
        fileio.atomic_write_text(target, "first")
        assert len(list(tmp_path.glob(".sp.json.*.tmp"))) == 1
        proc.kill()
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
    (tmp_path / ".other.json.1-abc.tmp").write_text("another target's temporary")
    # a dead writer of the target "sp.json.bak", whose name starts like ours
    (tmp_path / f".sp.json.bak.{_dead_pid()}-abc.tmp").write_text("not ours")
    fileio.atomic_write_text(target, "second")
    assert target.read_text() == "second"
    assert [p.name for p in tmp_path.glob(".sp.json.*.tmp")] == [p.name for p in tmp_path.glob(".sp.json.bak.*")]
    assert (tmp_path / ".other.json.1-abc.tmp").exists()


def test_atomic_directory_holds_the_complete_new_set_or_the_old_one(tmp_path):
    out = tmp_path / "report"
    with fileio.atomic_directory(out) as tmp:
        for name in ("a.txt", "b.txt"):
            (tmp / name).write_text("old")
    with pytest.raises(KeyboardInterrupt):
        with fileio.atomic_directory(out) as tmp:
            (tmp / "a.txt").write_text("new")
            raise KeyboardInterrupt
    assert sorted(p.name for p in out.iterdir()) == ["a.txt", "b.txt"]
    assert {p.read_text() for p in out.iterdir()} == {"old"}
    with fileio.atomic_directory(out) as tmp:
        (tmp / "c.txt").write_text("new")
    assert [p.name for p in out.iterdir()] == ["c.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["report"]  # no temporaries left


def _dead_pid():
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_compiled_library_build_removes_the_build_folders_of_killed_builds(tmp_path):
    from thrustvec_opt.native.toolchain import build_library, find_compiler

    compiler = find_compiler()
    if compiler is None:
        pytest.skip("no C compiler")
    target = tmp_path / "libx.so"
    stale = tmp_path / f".libx.so.{_dead_pid()}-abc.tmp"
    stale.mkdir()
    (stale / "half.o").write_bytes(b"\0" * 10)
    build_library({"x.c": "int f(void) { return 1; }\n"}, compiler, target)
    assert target.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["libx.so"]


def test_codegen_checks_every_output_file_before_writing_any(tmp_path, capsys):
    from thrustvec_opt.cli import main

    (tmp_path / "thrustvec_kin.c").mkdir()
    assert main(["codegen", "--out", str(tmp_path)]) == 2
    assert "thrustvec_kin.c' is an existing folder" in capsys.readouterr().err
    assert [p.name for p in tmp_path.iterdir()] == ["thrustvec_kin.c"]


def test_atomic_files_replace_a_set_as_a_whole_and_keep_modes(tmp_path):
    names = ["s.csv", "s.json", "s.npz"]
    for n in names:
        (tmp_path / n).write_text("old")
    os.chmod(tmp_path / "s.json", 0o600)
    (tmp_path / "mine.txt").write_text("not part of the set")
    with pytest.raises(KeyboardInterrupt):
        with fileio.atomic_files(tmp_path, names) as tmp:
            fileio.atomic_write_text(tmp / "s.csv", "new")
            raise KeyboardInterrupt  # interrupted after the first format
    assert {n: (tmp_path / n).read_text() for n in names} == dict.fromkeys(names, "old")
    with pytest.raises(OutputPathError, match=r"lacks \['s.npz'\]"):
        with fileio.atomic_files(tmp_path, names) as tmp:
            for n in names[:2]:
                fileio.atomic_write_text(tmp / n, "new")
    assert {(tmp_path / n).read_text() for n in names} == {"old"}
    with fileio.atomic_files(tmp_path, names) as tmp:
        for n in names:
            fileio.atomic_write_text(tmp / n, "new")
    assert {(tmp_path / n).read_text() for n in names} == {"new"}
    assert os.stat(tmp_path / "s.json").st_mode & 0o777 == 0o600
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(names + ["mine.txt"])


def test_atomic_files_holds_a_signal_back_until_the_whole_set_is_in_place(tmp_path, monkeypatch):
    names = ["a.txt", "b.txt"]
    real_replace = os.replace
    seen = []

    def replace_and_signal(src, dst):
        real_replace(src, dst)
        seen.append(os.path.basename(dst))
        if len(seen) == 1:
            signal.raise_signal(signal.SIGINT)  # arrives between the two renames

    monkeypatch.setattr(fileio.os, "replace", replace_and_signal)
    with pytest.raises(KeyboardInterrupt):
        with fileio.atomic_files(tmp_path, names) as tmp:
            for n in names:
                (tmp / n).write_text("new")
    assert seen == names and {(tmp_path / n).read_text() for n in names} == {"new"}


def test_atomic_files_removes_the_set_folder_of_a_killed_run(tmp_path):
    stale = tmp_path / f".s.csv.{_dead_pid()}-setabc.tmp"
    stale.mkdir()
    (stale / "s.csv").write_text("half")
    with fileio.atomic_files(tmp_path, ["s.json", "s.csv"]) as tmp:  # another order of formats
        for n in ("s.json", "s.csv"):
            (tmp / n).write_text("new")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.csv", "s.json"]
