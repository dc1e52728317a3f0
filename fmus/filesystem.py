"""What a build reads of the file system, read once per process while it does not change.

A build of a model on the MSL lists the library's folders five times (its input files, the
files rumoca reads, the library index, the source index, the FMU cache's key: 1 100
directories, 4 400 files) and hashes its 2 500 .mo files (21 MB) twice; a test run or an MSL
survey builds many models in one process.  Listings and digests are kept here and reused only
while what they were taken from is unchanged: a listing while every directory of its tree has
the same stamp, a digest while its file has (the stamp: modification and status-change times,
size, inode; the status-change time moves with every write and every change of the other
times, and no program can set it, so a copy that keeps the times, `cp -a`, is seen too).  File
systems' time stamps are coarse (a file rewritten in the same tick as its last read keeps its
time stamps), so only what had settled for SETTLED_S before it was read is kept: a file a test
or an editor has just written is read again each time, as git treats a "racily clean" file.
"""
from __future__ import annotations

import hashlib
import os
import time

SETTLED_S = 2.0

_listings: dict = {}   # (folder as given, cwd) -> (sorted paths, [(directory, stamp)])
_digests: dict = {}    # path -> (stamp, sha256 hex digest)


def _stamp(state: os.stat_result) -> tuple:
    return state.st_mtime_ns, state.st_ctime_ns, state.st_size, state.st_ino


def _settled(state: os.stat_result, read_at: float) -> bool:
    return max(state.st_mtime_ns, state.st_ctime_ns) < (read_at - SETTLED_S) * 1e9


def _stat(path: str) -> os.stat_result | None:
    try:
        return os.stat(path)
    except OSError:
        return None


def stamp(path: str) -> tuple | None:
    """What tells that a file is no longer the one read (its modification and status-change
    times, size and inode), or None where it cannot be read."""
    state = _stat(path)
    return _stamp(state) if state is not None else None


def _all_files(folder: str) -> list:
    key = (folder, None if os.path.isabs(folder) else os.getcwd())
    kept = _listings.get(key)
    if kept is not None and all((state := _stat(d)) is not None and _stamp(state) == stamp
                                for d, stamp in kept[1]):
        return kept[0]
    read_at = time.time()
    files, states = [], []
    for directory, _, names in os.walk(folder):
        states.append((directory, _stat(directory)))
        files += [os.path.join(directory, name) for name in names]
    files.sort()
    if states and all(state is not None and _settled(state, read_at) for _, state in states):
        _listings[key] = (files, [(d, _stamp(state)) for d, state in states])
    else:
        _listings.pop(key, None)
    return files


def files_under(folder: str, suffixes: tuple = ("",)) -> list:
    """The paths (os.path.join(folder, ...)) of the files at any depth under folder whose names
    end in one of suffixes (all files by default), sorted; [] for a folder that does not exist.
    Symbolic links to directories are not followed (os.walk's default)."""
    return [path for path in _all_files(folder) if path.endswith(suffixes)]


def real_paths(paths: list) -> list:
    """os.path.realpath of each of paths, each directory resolved once (a library's 2 500
    files are in a few hundred directories)."""
    directories = {}
    found = []
    for path in paths:
        directory, name = os.path.split(os.path.abspath(path))
        real = directories.get(directory)
        if real is None:
            real = directories[directory] = os.path.realpath(directory)
        joined = os.path.join(real, name)
        found.append(os.path.realpath(joined) if os.path.islink(joined) else joined)
    return found


def digest(path: str, data: bytes | None = None) -> str:
    """The SHA-256 hex digest of the file's bytes (data: those bytes, read already).  Raises
    OSError where the file cannot be read."""
    read_at = time.time()
    state = os.stat(path)
    stamp = _stamp(state)
    kept = _digests.get(path)
    if kept is not None and kept[0] == stamp:
        return kept[1]
    if data is None:
        with open(path, "rb") as f:
            data = f.read()
    found = hashlib.sha256(data).hexdigest()
    if _settled(state, read_at) and len(data) == state.st_size:
        _digests[path] = (stamp, found)
    else:
        _digests.pop(path, None)
    return found
