"""The exporter's listings and digests of files (fmus.filesystem), kept within a process: what
they report is what the file system holds now, whether the files are old or just written."""
import hashlib
import os
import time

from fmus import filesystem


def _age(folder, seconds):
    """Sets the modification time of folder, and of everything under it, seconds back."""
    past = time.time() - seconds
    for directory, _, names in os.walk(folder):
        for path in [directory] + [os.path.join(directory, n) for n in names]:
            os.utime(path, (past, past))


def test_a_listing_reports_a_file_added_to_an_old_tree_and_one_added_just_after_a_listing(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "x.mo").write_text("model x end x;")
    (tmp_path / "y.txt").write_text("")
    _age(tmp_path, 3600)
    assert filesystem.files_under(str(tmp_path)) == [str(tmp_path / "a" / "x.mo"), str(tmp_path / "y.txt")]
    assert filesystem.files_under(str(tmp_path), (".mo",)) == [str(tmp_path / "a" / "x.mo")]
    (tmp_path / "a" / "z.mo").write_text("")          # the directory's time stamp moves on
    assert filesystem.files_under(str(tmp_path), (".mo",)) == [str(tmp_path / "a" / "x.mo"),
                                                               str(tmp_path / "a" / "z.mo")]
    (tmp_path / "a" / "w.mo").write_text("")          # within the same tick as the last listing
    assert str(tmp_path / "a" / "w.mo") in filesystem.files_under(str(tmp_path), (".mo",))
    os.remove(tmp_path / "a" / "x.mo")
    assert str(tmp_path / "a" / "x.mo") not in filesystem.files_under(str(tmp_path))
    assert filesystem.files_under(str(tmp_path / "missing")) == []


def test_a_digest_is_of_the_bytes_the_file_holds_now(tmp_path):
    path = tmp_path / "m.mo"
    for text in (b"model a end a;", b"model b end b;"):   # same size, likely the same time stamp
        path.write_bytes(text)
        assert filesystem.digest(str(path)) == hashlib.sha256(text).hexdigest()
    old = tmp_path / "old.mo"
    old.write_bytes(b"model c end c;")
    _age(tmp_path, 3600)
    assert filesystem.digest(str(old)) == hashlib.sha256(b"model c end c;").hexdigest()
    old.write_bytes(b"model d end d;")              # rewritten: a new time stamp
    assert filesystem.digest(str(old)) == hashlib.sha256(b"model d end d;").hexdigest()
    os.replace(path, old)                           # another file (inode) in its place
    _age(tmp_path, 3600)
    assert filesystem.digest(str(old)) == hashlib.sha256(b"model b end b;").hexdigest()


def test_real_paths_resolve_linked_files_and_directories_as_realpath_does(tmp_path):
    (tmp_path / "real").mkdir()
    (tmp_path / "real" / "a.mo").write_text("")
    (tmp_path / "real" / "b.mo").write_text("")
    os.symlink(tmp_path / "real", tmp_path / "linked")
    os.symlink(tmp_path / "real" / "b.mo", tmp_path / "real" / "c.mo")
    paths = [str(tmp_path / "linked" / "a.mo"), str(tmp_path / "real" / "c.mo"),
             str(tmp_path / "real" / "missing.mo"), os.path.relpath(tmp_path / "real" / "a.mo")]
    assert filesystem.real_paths(paths) == [os.path.realpath(p) for p in paths]
