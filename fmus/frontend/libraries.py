"""Modelica libraries for a build (--library DIR, MODELICAPATH), and the part of them a model
can reach.

rumoca 0.10.2 parses and resolves every class of every library folder it is given, whatever
the model uses: 11-30 s and 1.4 GB for the Modelica Standard Library, again for every model.
So the build hands rumoca a copy of only the library files the model can reach (`closure`),
found from the names each file mentions, and keeps rumoca's flat model of a build for the next
one (`ParseCache`), keyed by the contents of every file it was made from.

Why the closure loses nothing: Modelica looks a name up (MLS 5.3) by its first part in the
enclosing classes of the reference, in their inherited elements, in their imports and at the
top level, and every further part among the members (own or inherited) of what the previous
part found.  `Universe.closure` starts from the model's class and follows every dotted name of
the text of every class it takes (and of the classes around it), so:
- the first part: the class of that name nested in any class around the reference, every
  class of that name nested in a class that one of those extends (by the base's last name,
  transitively, so more rather than fewer) or imports with `.*`, a top-level class of that
  name, and the target of an import alias of that name;
- each further part: the members of that name of every class the previous part may have
  found, and of the classes those extend (by last name again).
The copy holds every file that defines a class taken (whole, so with classes that are not
taken) and the package.mo of every package around it.  A class the full library would find is
therefore in the copy; a class the copy lacks can only make rumoca fail (it cannot find another
one instead, since the copy's classes are a subset of the library's, searched in the same
order), and then the build runs again on the whole library (fmus/frontend/flatten.py).  What each file
defines and mentions is read once per content (`read_files`, kept by the file's SHA-256).
"""
from __future__ import annotations

import collections
import contextlib
import hashlib
import json
import os
import pickle
import re
import shutil
import tempfile
from dataclasses import dataclass, field

from .. import filesystem
from .source_index import code_version

_SKIP = re.compile(r'//[^\n]*|/\*.*?\*/|"(?:\\.|[^"\\])*"', re.S)
_TOKEN = re.compile(r"[A-Za-z_]\w*|'(?:\\.|[^'\\])*'|[.;=*{]")
_NAME = re.compile(r"[A-Za-z_']")
_KINDS = {"class", "model", "record", "block", "connector", "type", "package", "function",
          "operator"}
_NOT_CLASS_ENDS = {"if", "for", "when", "while", ";"}
_KEYWORDS = set("""algorithm and annotation block break class connect connector constant
    constrainedby der discrete each else elseif elsewhen encapsulated end enumeration equation
    expandable extends external false final flow for function if import impure in initial inner
    input loop model not operator or outer output package parameter partial protected public
    pure record redeclare replaceable return stream then true type when while within""".split())
_TYPE_PREFIXES = {"input", "output", "flow", "stream", "discrete", "parameter", "constant"}
# The index of what files define and mention is kept per version of this module's code.
_INDEX_VERSION = code_version(__file__)


@dataclass
class FileInfo:
    """What a .mo file defines and mentions (from its text alone).

    classes: the full names of the classes it defines (from its `within` on); scopes: those
    and the packages around the file (the enclosing classes of its references); bases: full
    class name -> last names of what it extends (or, for a short class definition, is);
    aliases: import alias -> the dotted name it stands for; unqualified: last names of packages
    imported with `.*`; names: full class name -> the dotted names (tuples of parts) its own
    text mentions, those of its nested classes left to them ("" for the text outside every
    class, the `within` clause)."""
    classes: set = field(default_factory=set)
    scopes: set = field(default_factory=set)
    bases: dict = field(default_factory=dict)
    aliases: dict = field(default_factory=dict)
    unqualified: set = field(default_factory=set)
    names: dict = field(default_factory=dict)


def _scan(text: str) -> FileInfo:
    tokens = _TOKEN.findall(_SKIP.sub(" ", text))
    n, k, info = len(tokens), 0, FileInfo()
    within = []
    if tokens[:1] == ["within"]:
        k = 1
        while k < n and tokens[k] != ";":
            if tokens[k] != ".":
                within.append(tokens[k])
            k += 1
        k += 1
    info.scopes = {".".join(within[:j]) for j in range(1, len(within) + 1)}
    stack = list(within)

    def dotted(j):
        parts = [tokens[j]]
        while tokens[j] not in _KEYWORDS and j + 2 < n and tokens[j + 1] == "." and _NAME.match(tokens[j + 2]):
            parts.append(tokens[j + 2])
            j += 2
        return tuple(parts), j + 1

    while k < n:
        t = tokens[k]
        if t == "end" and k + 1 < n and tokens[k + 1] not in _NOT_CLASS_ENDS:
            if tokens[k + 1] in stack[len(within):]:
                while stack[-1] != tokens[k + 1]:
                    stack.pop()
                stack.pop()
            k += 2
            continue
        if t in _KINDS and (k == 0 or tokens[k - 1] != "."):
            j = k + 1
            if j < n and tokens[j] in ("record", "function"):   # operator record/function
                j += 1
            if j < n and tokens[j] == "extends":                 # model extends X (MLS 7.8)
                j += 1
            if j < n and _NAME.match(tokens[j]) and tokens[j] not in _KINDS:
                name = ".".join(stack + [tokens[j]])
                info.classes.add(name)
                info.scopes.add(name)
                if j + 1 < n and tokens[j + 1] == "=":          # short class definition
                    m = j + 2
                    while m < n and tokens[m] in _TYPE_PREFIXES:
                        m += 1
                    if m < n and _NAME.match(tokens[m]):
                        parts, _ = dotted(m)
                        info.names.setdefault(name, set()).add(parts)
                        info.bases.setdefault(name, set()).add(parts[-1])
                    k = j + 2
                    continue
                stack.append(tokens[j])
                k = j + 1
                continue
        if t == "extends" and k + 1 < n and _NAME.match(tokens[k + 1]):
            parts, k = dotted(k + 1)
            info.names.setdefault(".".join(stack), set()).add(parts)
            info.bases.setdefault(".".join(stack), set()).add(parts[-1])
            continue
        if t == "import" and k + 1 < n:
            if k + 3 < n and tokens[k + 2] == "=" and _NAME.match(tokens[k + 3]):
                alias = tokens[k + 1]
                parts, k = dotted(k + 3)
                info.aliases[alias] = parts
            elif _NAME.match(tokens[k + 1]):
                parts, k = dotted(k + 1)
                if k + 1 < n and tokens[k] == "." and tokens[k + 1] in ("*", "{"):
                    info.unqualified.add(parts[-1])
            else:
                k += 1
                continue
            info.names.setdefault(".".join(stack[len(within):]) and ".".join(stack), set()).add(parts)
            continue
        if _NAME.match(t) and (k < 2 or tokens[k - 1] != "." or tokens[k - 2] in _KEYWORDS
                               or not _NAME.match(tokens[k - 2])):   # .A.B: a global name
            parts, k = dotted(k)
            info.names.setdefault(".".join(stack[len(within):]) and ".".join(stack), set()).add(parts)
            continue
        k += 1
    return info


# ---- the library folders ------------------------------------------------------------------

def roots(libraries=()) -> list:
    """The library folders of a build: each of `libraries` (a folder of top-level packages, or
    a package directory, which stands for the folder it is in), then each MODELICAPATH entry;
    absolute, real, existing directories, each once, in that order."""
    found = []
    entries = list(libraries) + os.environ.get("MODELICAPATH", "").split(os.pathsep)
    for entry in filter(None, entries):
        folder = os.path.realpath(entry)
        if os.path.isfile(os.path.join(folder, "package.mo")):
            folder = os.path.dirname(folder)
        if os.path.isdir(folder) and folder not in found:
            found.append(folder)
    return found


def modelica_files(folder: str) -> list:
    """The .mo files under folder, sorted."""
    return filesystem.files_under(folder, (".mo",))


def package_root(path: str, library_roots: list) -> str | None:
    """The library folder that holds `path` (a package directory or its package.mo) as one of
    its top-level packages, or None."""
    directory = os.path.realpath(path)
    if os.path.basename(directory) == "package.mo":
        directory = os.path.dirname(directory)
    if not os.path.isfile(os.path.join(directory, "package.mo")):
        return None
    parent = os.path.dirname(directory)
    return parent if parent in library_roots else None


# ---- what each file defines and mentions ----------------------------------------------------

# The index file's content as this process last read or wrote it: path -> (its stamp then,
# fmus.filesystem.stamp; the index); a build in the same process reads it again only if
# another process has replaced it since.
_loaded_indexes: dict = {}


class _FileIndex:
    """FileInfo by the SHA-256 of a file's bytes, kept in the cache folder across builds (a
    file whose content changed is simply read again)."""

    def __init__(self, cache_dir: str | None):
        self.path = os.path.join(cache_dir, f"files-v{_INDEX_VERSION}.pickle") if cache_dir else None
        self.known, self.added = {}, 0
        stamp = filesystem.stamp(self.path) if self.path else None
        if stamp is None:
            return
        loaded = _loaded_indexes.get(self.path)
        if loaded is not None and loaded[0] == stamp:
            self.known = loaded[1]
            return
        try:
            with open(self.path, "rb") as f:
                self.known = pickle.load(f)
        except (OSError, EOFError, pickle.UnpicklingError, AttributeError, ValueError):
            self.known = {}
        _loaded_indexes[self.path] = (stamp, self.known)

    def info(self, digest: str, data: bytes) -> FileInfo:
        if digest not in self.known:
            self.known[digest] = _scan(data.decode("utf-8", errors="replace"))
            self.added += 1
        return self.known[digest]

    def save(self):
        if not (self.path and self.added):
            return
        partial = f"{self.path}.{os.getpid()}.partial"
        try:
            with open(partial, "wb") as f:
                pickle.dump(self.known, f, protocol=pickle.HIGHEST_PROTOCOL)
            os.replace(partial, self.path)
            _loaded_indexes[self.path] = (filesystem.stamp(self.path), self.known)
        except OSError:
            with contextlib.suppress(OSError):
                os.remove(partial)


def read_files(paths: list, cache_dir: str | None) -> dict:
    """{path: (sha256 hex digest, FileInfo)} of the readable files among paths."""
    index = _FileIndex(cache_dir)
    found = {}
    for path in paths:
        try:
            digest = filesystem.digest(path)
            if digest not in index.known:   # read and scanned only if new
                with open(path, "rb") as f:
                    data = f.read()
                digest = filesystem.digest(path, data)
                index.info(digest, data)
        except OSError:
            continue
        found[path] = (digest, index.known[digest])
    index.save()
    return found


# ---- the closure ------------------------------------------------------------------------------

class Universe:
    """The classes of a set of files, for `closure`."""

    def __init__(self, files: dict):
        self.files = files                                    # path -> (digest, FileInfo)
        self.defined = {}                                     # full class name -> its file
        self.children = collections.defaultdict(set)          # (parent's last name, name) -> full names
        self.bases = collections.defaultdict(set)             # full class name -> base last names
        self.bases_by_last = collections.defaultdict(set)     # last name -> base last names
        for path, (_, info) in files.items():
            for name in info.classes:
                self.defined.setdefault(name, path)
            for name, bases in info.bases.items():
                self.bases[name] |= bases
                self.bases_by_last[name.rpartition(".")[2]] |= bases
        for name in self.defined:
            parent, _, last = name.rpartition(".")
            self.children[(parent.rpartition(".")[2] if parent else None, last)].add(name)

    def _ancestry(self, last_names) -> set:
        """The last names given and, transitively, the last names of what classes of those
        names extend."""
        found, todo = set(), list(last_names)
        while todo:
            name = todo.pop()
            if name not in found:
                found.add(name)
                todo.extend(self.bases_by_last.get(name, ()))
        return found

    def _members(self, owners: set, name: str) -> set:
        found = set()
        for owner in owners:
            if owner + "." + name in self.defined:
                found.add(owner + "." + name)
            for base in self._ancestry(self.bases.get(owner, ())):
                found |= self.children.get((base, name), set())
        return found

    def closure(self, start: list) -> set:
        """The files that define the classes `start` and every class a name in them may refer
        to, transitively (the module's docstring), with the classes around each."""
        need, done, todo = set(), set(), list(start)
        while todo:
            name = todo.pop()
            if name in done or name not in self.defined:
                continue
            done.add(name)
            path = self.defined[name]
            need.add(path)
            parts = name.split(".")
            scopes = [".".join(parts[:k]) for k in range(1, len(parts) + 1)]
            todo.extend(scopes[:-1])                      # the classes around it
            info = self.files[path][1]
            inherited = self._ancestry(set().union(*[self.bases.get(s, set()) for s in scopes])
                                       | info.unqualified)
            for written in info.names.get(name, ()):
                for dotted in {written, info.aliases.get(written[0], written[:1]) + written[1:]}:
                    first = dotted[0]
                    found = {first} if first in self.defined else set()
                    found |= {f"{s}.{first}" for s in scopes if f"{s}.{first}" in self.defined}
                    for base in inherited:
                        found |= self.children.get((base, first), set())
                    for part in dotted[1:]:
                        todo.extend(found)
                        found = self._members(found, part)
                    todo.extend(found)
        return need


# ---- the copy rumoca is given -------------------------------------------------------------------

class Subset:
    """A temporary copy of some files of the library folders, one folder per library folder
    (`roots`, in the same order), each file at its relative path, with the package.order of
    every directory copied.  `original(text)` puts the library's own paths back into text.
    texts: path -> the text to write for that file instead of its own (a rewritten copy)."""

    def __init__(self, files: list, library_roots: list, texts: dict | None = None):
        self.library_roots = list(library_roots)
        self.directory = tempfile.mkdtemp(prefix="fmus-libraries-")
        self.roots = []
        for k, _ in enumerate(self.library_roots):
            self.roots.append(os.path.join(self.directory, f"lib{k}"))
            os.makedirs(self.roots[-1])
        for path in files:
            target = self.copied(path)
            os.makedirs(os.path.dirname(target), exist_ok=True)
            if texts and path in texts:
                with open(target, "w", encoding="utf-8") as f:
                    f.write(texts[path])
            else:
                shutil.copyfile(path, target)
            order = os.path.join(os.path.dirname(path), "package.order")
            if os.path.isfile(order) and not os.path.exists(os.path.join(os.path.dirname(target), "package.order")):
                shutil.copyfile(order, os.path.join(os.path.dirname(target), "package.order"))

    def _root_of(self, path: str) -> int:
        for k, root in enumerate(self.library_roots):
            if path.startswith(root + os.sep):
                return k
        raise ValueError(f"{path} is in no library folder")

    def copied(self, path: str) -> str:
        """The copy's path of a library file (or package directory)."""
        path = os.path.realpath(path)
        k = self._root_of(path)
        return os.path.join(self.roots[k], os.path.relpath(path, self.library_roots[k]))

    def original(self, text: str) -> str:
        for copy, root in zip(self.roots, self.library_roots):
            text = text.replace(copy, root)
        return text

    def remove(self):
        shutil.rmtree(self.directory, ignore_errors=True)


# ---- rumoca's flat models, kept -------------------------------------------------------------

class ParseCache:
    """rumoca's flat model of a build, by a key over everything it was made from: the rumoca
    version, the class, the path rumoca loaded and every file it was given, each by its path
    and the SHA-256 of its content.  A changed file changes the key: a kept flat model is never
    served for sources that differ from the ones it was made from."""

    def __init__(self, cache_dir: str | None):
        self.directory = os.path.join(cache_dir, "flat") if cache_dir else None

    @staticmethod
    def key(version: str, model_name: str, load_path: str, files: dict) -> str:
        digest = hashlib.sha256()
        for text in (version, model_name, os.path.realpath(load_path)):
            digest.update(text.encode() + b"\0")
        for path in sorted(files):
            digest.update(f"{path}\0{files[path]}\0".encode())
        return digest.hexdigest()[:40]

    def get(self, key: str):
        """(flat, [(source id, path)], padded, {path: text} of the files rumoca was given
        rewritten) kept under key, or None."""
        if not self.directory:
            return None
        try:
            with open(os.path.join(self.directory, key + ".json")) as f:
                kept = json.load(f)
            return (kept["flat"], [tuple(s) for s in kept["sources"]], kept["padded"],
                    kept["rewritten"])
        except (OSError, ValueError, KeyError):
            return None

    def put(self, key: str, flat: dict, sources: list, padded: bool, rewritten: dict):
        if not self.directory:
            return
        try:
            os.makedirs(self.directory, exist_ok=True)
            path = os.path.join(self.directory, key + ".json")
            partial = f"{path}.{os.getpid()}.partial"
            with open(partial, "w") as f:
                # json.dumps encodes in C; json.dump encodes in Python, chunk by chunk: four
                # times slower on an MSL example's flat model (0.44 s against 0.10 s)
                f.write(json.dumps({"flat": flat, "sources": sources, "padded": padded,
                                    "rewritten": rewritten}))
            os.replace(partial, path)
        except OSError:
            return
