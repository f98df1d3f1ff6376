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


# ---------------------------------------------------------------- what makes a write atomic (issue 24, item 23)

def test_the_target_keeps_its_old_content_until_the_write_commits(tmp_path):
    target = tmp_path / "f.txt"
    target.write_text("old")
    with fileio.atomic_write(target) as fh:
        fh.write("new, half")
        fh.flush()
        # mid-write the reader still sees the complete old file (a plain open() would have
        # truncated it)
        assert target.read_text() == "old"
        fh.write(" and done")
    assert target.read_text() == "new, half and done"


def test_the_data_reach_the_disk_before_the_rename(tmp_path, monkeypatch):
    events = []
    real_fsync, real_replace = os.fsync, os.replace
    monkeypatch.setattr(fileio.os, "fsync", lambda fd: (events.append("fsync"), real_fsync(fd))[1])
    monkeypatch.setattr(fileio.os, "replace", lambda a, b: (events.append("replace"), real_replace(a, b))[1])
    fileio.atomic_write_text(tmp_path / "f.txt", "data")
    assert events == ["fsync", "replace"]


def test_a_recorded_signal_stops_the_rename(tmp_path):
    from thrustvec_opt.util import interrupt

    target = tmp_path / "f.txt"
    target.write_text("old")
    interrupt.received.append(signal.SIGINT)   # a signal a C extension swallowed while writing
    try:
        with pytest.raises(KeyboardInterrupt):
            with fileio.atomic_write(target) as fh:
                fh.write("new")
    finally:
        interrupt.received.clear()
    assert target.read_text() == "old" and not list(tmp_path.glob(".*.tmp"))


def test_a_set_across_folders_is_all_new_or_all_old(tmp_path):
    a, b = tmp_path / "one" / "a.png", tmp_path / "two" / "b.csv"
    for p in (a, b):
        p.parent.mkdir()
        p.write_text("old")
    with pytest.raises(KeyboardInterrupt):
        with fileio.atomic_paths([a, b]) as tmp:
            assert tmp[a].name == "a.png" and tmp[b].name == "b.csv"   # the writers see the suffixes
            tmp[a].write_text("new")
            raise KeyboardInterrupt   # before b is written
    assert a.read_text() == b.read_text() == "old"
    assert not list(tmp_path.rglob(".*.tmp"))
    with fileio.atomic_paths([a, b]) as tmp:
        tmp[a].write_text("new a")
        tmp[b].write_text("new b")
    assert (a.read_text(), b.read_text()) == ("new a", "new b")
    with pytest.raises(OutputPathError, match="more than once"):
        with fileio.atomic_paths([a, a]):
            pass
    with pytest.raises(OutputPathError, match="more than once"):
        with fileio.atomic_files(tmp_path, ["x.csv", "x.csv"]):
            pass


# ---------------------------------------------------------------- symbolic links are written through (item 4)

def test_a_link_to_a_file_stays_a_link_and_its_target_gets_the_content(tmp_path):
    real = tmp_path / "real.png"
    real.write_text("old")
    link = tmp_path / "link.png"
    link.symlink_to(real)
    assert fileio.check_writable(link) == link
    fileio.atomic_write_text(link, "new")
    assert link.is_symlink() and real.read_text() == "new"
    dangling = tmp_path / "dangling.png"
    dangling.symlink_to(tmp_path / "created.png")
    fileio.atomic_write_text(dangling, "made")
    assert dangling.is_symlink() and (tmp_path / "created.png").read_text() == "made"
    os.chmod(real, 0o444)
    with pytest.raises(OutputPathError, match="read-only"):
        fileio.check_writable(link)   # checked as its target


def test_a_link_to_a_folder_stays_a_link_when_the_folder_is_replaced(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    (real / "old.txt").write_text("old")
    link = tmp_path / "results"
    link.symlink_to(real)
    with fileio.atomic_directory(link) as tmp:
        (tmp / "new.txt").write_text("new")
    assert link.is_symlink() and sorted(p.name for p in real.iterdir()) == ["new.txt"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_a_link_in_a_file_set_must_point_into_the_sets_folder(tmp_path):
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "a.csv").symlink_to(tmp_path / "elsewhere" / "a.csv")
    with pytest.raises(OutputPathError, match="outside the folder of its file set"):
        with fileio.atomic_files(tmp_path / "out", ["a.csv", "b.csv"]):
            raise AssertionError("refused before the work")
    (tmp_path / "out" / "c.csv").symlink_to("d.csv")   # inside the folder: written through
    with fileio.atomic_files(tmp_path / "out", ["c.csv"]) as tmp:
        (tmp / "c.csv").write_text("set")
    assert (tmp_path / "out" / "c.csv").is_symlink() and (tmp_path / "out" / "d.csv").read_text() == "set"
