"""Which classes a Modelica source defines, and of what kind: for the messages the exporter
gives when the class it was asked for is missing or is not a model.

rumoca does not list the classes it parsed, and says only "could not be compiled" for a name
it cannot use; this module reads the class headers (`within`, `partial model X`, `connector
Y = ...`, `end X;`) of the files rumoca reads, skipping comments and strings.  It is a reader
for messages, not a parser: it never decides whether a model is exported.
"""
from __future__ import annotations

import bisect
import difflib
import os
import re
from dataclasses import dataclass

from .. import filesystem
from .source_index import read_source

_TOKENS = re.compile(r"//[^\n]*|/\*.*?\*/|\"(?:\\.|[^\"\\])*\"|'(?:\\.|[^'\\])*'|[A-Za-z_]\w*|\S",
                     re.S)
_KINDS = {"model", "block", "connector", "function", "package", "record", "type", "class",
          "operator"}
_PREFIXES = {"encapsulated", "partial", "final", "replaceable", "redeclare", "inner", "outer",
             "expandable", "pure", "impure"}
EXPORTABLE = {"model", "block", "class"}


@dataclass(frozen=True)
class ClassInfo:
    name: str           # full name, e.g. HMMWV.Subsystems.Vehicle
    kind: str           # model, block, connector, function, package, record, type, class ...
    partial: bool
    file: str
    line: int

    def where(self) -> str:
        relative = os.path.relpath(self.file)
        return f"{self.file if relative.startswith('..') else relative}:{self.line}"


def source_files(path: str) -> list:
    """The .mo files rumoca reads for `path`: every .mo file of a package directory (at any
    depth), or a .mo file and the .mo files beside it."""
    if os.path.isdir(path):
        return filesystem.files_under(path, (".mo",))
    directory = os.path.dirname(os.path.abspath(path))
    return sorted({os.path.abspath(path)} | {os.path.join(directory, f) for f in os.listdir(directory)
                                            if f.endswith(".mo")})


def read_classes(files: list) -> dict:
    """{full name: ClassInfo} of the classes the files define (unreadable files are skipped)."""
    found = {}
    for file in files:
        text = read_source(file)
        if text is None:
            continue
        for info in _classes_in(text, file):
            found.setdefault(info.name, info)
    return found


def _classes_in(text: str, file: str):
    line_starts = [0] + [m.end() for m in re.finditer("\n", text)]
    tokens = [(m.group(), m.start()) for m in _TOKENS.finditer(text)
              if not m.group().startswith(("//", "/*", '"'))]
    within, stack, partial, k = [], [], False, 0
    while k < len(tokens):
        word = tokens[k][0]
        if word == "within":
            k += 1
            within = []
            while k < len(tokens) and tokens[k][0] != ";":
                if tokens[k][0] != ".":
                    within.append(tokens[k][0])
                k += 1
        elif word == "end":
            if k + 1 < len(tokens) and stack and tokens[k + 1][0] == stack[-1]:
                stack.pop()
            k += 1
        elif word == "partial":
            partial = True
        elif word in _KINDS and k + 1 < len(tokens):
            kind = word
            if word == "operator" and tokens[k + 1][0] in ("record", "function"):
                k += 1
                kind = f"operator {tokens[k][0]}"
            k += 1
            if tokens[k][0] == "extends" and k + 1 < len(tokens):   # `model extends X`
                k += 1
            name, start = tokens[k]
            yield ClassInfo(".".join(within + stack + [name]), kind, partial, file,
                            bisect.bisect_right(line_starts, start))
            partial = False
            if k + 1 < len(tokens) and tokens[k + 1][0] == "=":   # short class definition
                while k < len(tokens) and tokens[k][0] != ";":
                    k += 1
            else:
                stack.append(name)
        elif word not in _PREFIXES:
            partial = False
        k += 1


def why_not_exportable(classes: dict, name: str) -> str | None:
    """What is wrong with `name` as the model to export, said for a user: not defined (with the
    classes close to that name), or a function, connector, package ... (with where it is); None
    when it is a model, block or class that is not partial."""
    info = classes.get(name)
    if info is None:
        close = close_names(classes, name)
        return (f"there is no class {name}" +
                (f"; did you mean {' or '.join(close)}?" if close else ""))
    if info.kind in EXPORTABLE and not info.partial:
        return None
    if info.partial:
        return (f"{name} ({info.where()}) is a partial {info.kind}: incomplete by design; export "
                "a model that extends it")
    what = f"{name} ({info.where()}) is a{'n' if info.kind[0] in 'aeiou' else ''} {info.kind}, not a model"
    inside = [c for c in _exportable(classes) if c.startswith(name + ".")]
    if inside:
        what += f"; the models in it: {', '.join(inside[:8])}{', ...' if len(inside) > 8 else ''}"
    return what


def _exportable(classes: dict) -> list:
    return sorted(n for n, c in classes.items() if c.kind in EXPORTABLE and not c.partial)


def close_names(classes: dict, name: str, n: int = 3) -> list:
    """Up to n models or blocks whose names are close to `name` (spelling, or the same last
    part in another package)."""
    candidates = _exportable(classes)
    package, _, last = name.rpartition(".")
    by_last = {}
    for c in candidates:
        by_last.setdefault(c.split(".")[-1].lower(), []).append(c)
    close = [c for short in difflib.get_close_matches(last.lower(), list(by_last), n=n, cutoff=0.75)
             for c in by_last[short]]
    # the same package first
    close.sort(key=lambda c: c.rpartition(".")[0] != package)
    return close[:n]
