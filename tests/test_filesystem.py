"""The exporter's listings and digests of files (fmus.filesystem), kept within a process: what
they report is what the file system holds now, whether the files are old or just written."""
import hashlib
import os
import time

import pytest

from fmus import filesystem


@pytest.fixture
def everything_settled(monkeypatch):
    """Every file counts as settled however new, so that listings and digests are kept: what
    is tested is that a change of the stamp is seen.  A pause before each change makes its
    stamp differ on any file system's clock."""
    monkeypatch.setattr(filesystem, "SETTLED_S", -1e6)
    return lambda: time.sleep(0.05)


def sha(data):
    return hashlib.sha256(data).hexdigest()


def test_a_kept_listing_sees_files_added_and_removed(tmp_path, everything_settled):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "x.mo").write_text("model x end x;")
    (tmp_path / "y.txt").write_text("")
    assert filesystem.files_under(str(tmp_path)) == [str(tmp_path / "a" / "x.mo"), str(tmp_path / "y.txt")]
    assert filesystem.files_under(str(tmp_path), (".mo",)) == [str(tmp_path / "a" / "x.mo")]
    everything_settled()
    (tmp_path / "a" / "z.mo").write_text("")
    assert filesystem.files_under(str(tmp_path), (".mo",)) == [str(tmp_path / "a" / "x.mo"),
                                                               str(tmp_path / "a" / "z.mo")]
    everything_settled()
    os.remove(tmp_path / "a" / "x.mo")
    assert filesystem.files_under(str(tmp_path)) == [str(tmp_path / "a" / "z.mo"), str(tmp_path / "y.txt")]
    assert filesystem.files_under(str(tmp_path / "missing")) == []


def test_a_listing_of_files_just_written_is_taken_again(tmp_path):
    """Without a pause, within one tick of a coarse clock: not kept, so never stale."""
    (tmp_path / "x.mo").write_text("")
    assert filesystem.files_under(str(tmp_path)) == [str(tmp_path / "x.mo")]
    (tmp_path / "w.mo").write_text("")
    assert filesystem.files_under(str(tmp_path)) == [str(tmp_path / "w.mo"), str(tmp_path / "x.mo")]


def test_a_kept_digest_sees_a_file_rewritten_even_with_its_old_size_and_times(tmp_path,
                                                                               everything_settled):
    path = tmp_path / "m.mo"
    path.write_bytes(b"model c end c;")
    assert filesystem.digest(str(path)) == sha(b"model c end c;")
    before = os.stat(path)
    everything_settled()
    with open(path, "r+b") as f:                    # in place: the same inode and size
        f.write(b"model d end d;")
    os.utime(path, ns=(before.st_atime_ns, before.st_mtime_ns))   # and its times, as cp -a
    assert os.stat(path).st_mtime_ns == before.st_mtime_ns and os.stat(path).st_ino == before.st_ino
    assert filesystem.digest(str(path)) == sha(b"model d end d;")
    other = tmp_path / "other.mo"
    other.write_bytes(b"model e end e;")
    everything_settled()
    os.replace(other, path)                         # another file in its place
    assert filesystem.digest(str(path)) == sha(b"model e end e;")


def test_a_digest_of_a_file_just_written_is_taken_again(tmp_path):
    path = tmp_path / "m.mo"
    for text in (b"model a end a;", b"model b end b;"):   # same size, maybe the same tick
        path.write_bytes(text)
        assert filesystem.digest(str(path)) == sha(text)


def test_real_paths_resolve_linked_files_and_directories_as_realpath_does(tmp_path):
    (tmp_path / "real").mkdir()
    (tmp_path / "real" / "a.mo").write_text("")
    (tmp_path / "real" / "b.mo").write_text("")
    os.symlink(tmp_path / "real", tmp_path / "linked")
    os.symlink(tmp_path / "real" / "b.mo", tmp_path / "real" / "c.mo")
    paths = [str(tmp_path / "linked" / "a.mo"), str(tmp_path / "real" / "c.mo"),
             str(tmp_path / "real" / "missing.mo"), os.path.relpath(tmp_path / "real" / "a.mo")]
    assert filesystem.real_paths(paths) == [os.path.realpath(p) for p in paths]
