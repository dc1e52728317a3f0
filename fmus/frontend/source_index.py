"""What the flat model does not carry, read from the Modelica source text: where each class is
defined, its `experiment` annotation, the literals and descriptions of an enumeration type,
and the first place a class (or a class it uses) mentions a name.

rumoca's flat model drops class annotations and enumeration literal descriptions, and its
error messages name a variable without a place; this module tokenizes the files rumoca read
(comments and strings are skipped) and indexes their class definitions by full name.
"""
from __future__ import annotations

import collections
import hashlib
import os
import re
from dataclasses import dataclass, field

from .. import filesystem

# One token a match, the white space before it skipped; group 1: a comment (dropped), then
# string, identifier, number and operator.
_TOKEN = re.compile(r"""\s*(?:
    (//[^\n]*|/\*.*?\*/)
  | ("[^"\\]*(?:\\.[^"\\]*)*")
  | ([A-Za-z_][A-Za-z_0-9]*|'(?:[^'\\]|\\.)*')
  | (\d+\.?\d*(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?)
  | (\.\+|\.-|\.\*|\./|\.\^|<=|>=|==|<>|:=|\S))
""", re.VERBOSE | re.DOTALL)
_KINDS = {2: "string", 3: "ident", 4: "number", 5: "op"}

_CLASS_KINDS = {"class", "model", "record", "block", "connector", "type", "package", "function"}
_PREFIXES = {"encapsulated", "partial", "final", "replaceable", "redeclare", "inner", "outer",
             "expandable", "pure", "impure", "operator"}


@dataclass(slots=True)
class Token:
    kind: str
    text: str
    start: int


@dataclass
class ClassInfo:
    """A class definition: its file, tokens [first, last) of its body (after the name) and the
    nested classes' token ranges (to skip them)."""
    name: str
    path: str
    text: str
    tokens: tuple
    keyword: int         # index of the class keyword (model, type, ...)
    first: int
    last: int
    nested: list = field(default_factory=list)

    def own_tokens(self):
        """(index, token) of the class's own tokens, without its nested classes."""
        k = self.first
        nested = sorted(self.nested)
        while k < self.last:
            skip = next((b for a, b in nested if a == k), None)
            if skip is not None:
                k = skip
                continue
            yield k, self.tokens[k]
            k += 1

    def line(self, token: Token) -> int:
        return self.text.count("\n", 0, token.start) + 1


def code_version(module_file: str) -> str:
    """A short hash of a Python module's own source (its __file__): a parse cache's key part that
    changes whenever the module that rewrote or indexed the cached text changes."""
    with open(module_file, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()[:16]


def read_source(path: str) -> str | None:
    """The text of a Modelica file (bytes that are no UTF-8 replaced), or None where it cannot
    be read."""
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            return f.read()
    except OSError:
        return None


# The tokens of the texts tokenized last, up to _TOKENIZED_LIMIT characters of text: the builds
# in one process (a test run, an MSL survey) index the same library files again and again, a
# third of a build's time on the MSL before.
_tokenized: collections.OrderedDict = collections.OrderedDict()   # text -> its tokens
_TOKENIZED_LIMIT = 4_000_000
_tokenized_characters = 0


def tokenize(text: str) -> tuple:
    """The tokens of a Modelica text (comments dropped), in order; the same tuple for the same
    text while it is among the last tokenized (the tuple and its tokens are not to be changed)."""
    global _tokenized_characters
    kept = _tokenized.get(text)
    if kept is not None:
        _tokenized.move_to_end(text)
        return kept
    tokens = tuple(Token(_KINDS[match.lastindex], match.group(match.lastindex),
                         match.start(match.lastindex))
                   for match in _TOKEN.finditer(text)
                   if match.lastindex is not None and match.lastindex > 1)
    _tokenized[text] = tokens
    _tokenized_characters += len(text)
    while _tokenized_characters > _TOKENIZED_LIMIT and len(_tokenized) > 1:
        oldest, _ = _tokenized.popitem(last=False)
        _tokenized_characters -= len(oldest)
    return tokens


class SourceIndex:
    """The class definitions of a set of Modelica files, by full name.  Files are read and
    indexed when a class is looked up: first the ones Modelica's file layout says may hold
    it, the others only if it is in none of them."""

    def __init__(self, paths: list, root: str | None = None, texts: dict | None = None):
        """paths: the .mo files; root: the directory of the top package (package.mo), if any;
        texts: real path -> the text to index for that file instead of its own (the text rumoca
        was given, fmus.frontend.object_parameters)."""
        self.classes: dict[str, ClassInfo] = {}
        self._unread = dict.fromkeys(paths)   # in order; a dict for the look-ups
        self._root = root
        self._texts = texts or {}

    @classmethod
    def of(cls, path: str, texts: dict | None = None) -> SourceIndex:
        """The index of a .mo file, or of every .mo file of the package whose package.mo is
        `path` (texts as for SourceIndex()).  Files that cannot be read are left out."""
        if os.path.basename(path) == "package.mo":
            root = os.path.dirname(path)
            return cls(filesystem.files_under(root, (".mo",)), root, texts)
        return cls([path], texts=texts)

    def _read(self, path: str):
        if path not in self._unread:
            return
        del self._unread[path]
        given = self._texts.get(os.path.realpath(path)) if self._texts else None
        if given is not None:
            self._index(path, given)
            return
        text = read_source(path)
        if text is not None:
            self._index(path, text)

    def _read_all(self):
        for path in list(self._unread):
            self._read(path)

    def _candidates(self, name: str) -> list:
        """The files that may define class `name` in a package directory (MLS 13.4)."""
        if self._root is None:
            return list(self._unread)
        parts = name.split(".")[1:]
        found = []
        for k in range(len(parts), -1, -1):
            directory = os.path.join(self._root, *parts[:k])
            found += [directory + ".mo", os.path.join(directory, "package.mo")]
        return [p for p in found if p in self._unread]

    def _index(self, path: str, text: str):
        tokens = tokenize(text)
        within = []
        k = 0
        if tokens and tokens[0].text == "within":
            k = 1
            while k < len(tokens) and tokens[k].text != ";":
                if tokens[k].kind == "ident":
                    within.append(tokens[k].text)
                k += 1
            k += 1
        stack = []   # open ClassInfo objects
        while k < len(tokens):
            t = tokens[k]
            if t.kind == "ident" and t.text == "end" and stack and k + 1 < len(tokens) \
                    and tokens[k + 1].text == stack[-1].name.split(".")[-1]:
                info = stack.pop()
                info.last = k
                if stack:
                    stack[-1].nested.append((info.keyword, k + 3))
                k += 3
                continue
            j = k + 1
            if t.kind == "ident" and t.text in _CLASS_KINDS and _starts_definition(tokens, k) \
                    and j < len(tokens) and tokens[j].kind == "ident" and tokens[j].text != "extends":
                prefix = stack[-1].name if stack else ".".join(within)
                name = f"{prefix}.{tokens[j].text}" if prefix else tokens[j].text
                if j + 1 < len(tokens) and tokens[j + 1].text == "=":   # short class definition
                    end = _statement_end(tokens, j + 1)
                    self.classes[name] = ClassInfo(name, path, text, tokens, k, j + 1, end)
                    if stack:
                        stack[-1].nested.append((k, end + 1))
                    k = end + 1
                    continue
                info = ClassInfo(name, path, text, tokens, k, j + 1, len(tokens))
                self.classes[name] = info
                stack.append(info)
                k = j + 1
                continue
            k += 1

    def find(self, name: str, everywhere: bool = True) -> ClassInfo | None:
        """The class `name`: looked for in the files the file layout says may hold it, then
        (if `everywhere`) in every file."""
        for path in [None] + self._candidates(name):
            if path is not None:
                self._read(path)
            if name in self.classes:
                return self.classes[name]
        if everywhere:
            self._read_all()
        return self.classes.get(name)

    def resolve(self, name: str, scope: str) -> ClassInfo | None:
        """The class a (possibly relative) name refers to from inside class `scope`: looked
        up in scope and its enclosing classes, innermost first."""
        self._read_all()
        parts = scope.split(".")
        for k in range(len(parts), -1, -1):
            candidate = ".".join(parts[:k] + [name])
            if candidate in self.classes:
                return self.classes[candidate]
        return None

    def experiment(self, name: str) -> dict:
        """The `experiment` annotation of class `name`: {'StartTime': 0.0, ...} (empty if
        it has none)."""
        info = self.find(name)
        if info is None:
            return {}
        own = list(info.own_tokens())
        for n, (_, t) in enumerate(own):
            if t.text == "annotation" and n + 1 < len(own) and own[n + 1][1].text == "(":
                inner = info.tokens[own[n + 1][0] + 1:_closing(info.tokens, own[n + 1][0])]
                for m, u in enumerate(inner):
                    if u.text == "experiment" and m + 1 < len(inner) and inner[m + 1].text == "(":
                        return _numeric_arguments(inner[m + 2:_closing(inner, m + 1)])
        return {}

    def enumeration(self, name: str):
        """(description, [(literal, description)]) of `type name = enumeration(...)`, or None."""
        info = self.find(name)
        if info is None:
            return None
        tokens = info.tokens[info.first:info.last + 1]
        if len(tokens) < 3 or tokens[0].text != "=" or tokens[1].text != "enumeration":
            return None
        close = _closing(tokens, 2)
        literals, k = [], 3
        while k < close:
            t = tokens[k]
            if t.kind == "ident" and tokens[k + 1].text == "(":   # annotation(...)
                k = _closing(tokens, k + 1)
            elif t.kind == "ident":
                description = ""
                if tokens[k + 1].kind == "string":
                    description = _string(tokens[k + 1].text)
                literals.append((t.text.strip("'"), description))
            k += 1
        after = tokens[close + 1] if close + 1 < len(tokens) else None
        return (_string(after.text) if after is not None and after.kind == "string" else "",
                literals)

    def first_use(self, word: str, name: str) -> str | None:
        """'file:line' of the first token `word` in class `name` or, breadth first, in the
        classes its own text names; None if it is in none of them."""
        start = self.find(name)
        if start is None:
            return None
        queue, seen = [start], {start.name}
        while queue:
            info = queue.pop(0)
            for _, t in info.own_tokens():
                if t.kind == "ident" and t.text == word:
                    return f"{_relative(info.path)}:{info.line(t)}"
            for k, t in info.own_tokens():
                if t.kind != "ident" or (k > 0 and info.tokens[k - 1].text == "."):
                    continue
                dotted = [t.text]
                j = k + 1
                while j + 1 < len(info.tokens) and info.tokens[j].text == "." \
                        and info.tokens[j + 1].kind == "ident":
                    dotted.append(info.tokens[j + 1].text)
                    j += 2
                used = self.resolve(".".join(dotted), info.name)
                if used is not None and used.name not in seen:
                    seen.add(used.name)
                    queue.append(used)
        return None


def _starts_definition(tokens, k) -> bool:
    """Whether the class keyword at k begins a definition: after the previous element's `;`,
    `public`/`protected`, or the header (name and description) of the enclosing class."""
    j = k - 1
    while j >= 0 and tokens[j].text in _PREFIXES:
        j -= 1
    if j >= 0 and tokens[j].kind == "string":
        j -= 1
    return (j < 0 or tokens[j].text in (";", "public", "protected")
            or (j > 0 and tokens[j].kind == "ident" and tokens[j - 1].text in _CLASS_KINDS))


def _statement_end(tokens, k, ends=(";",)) -> int:
    """Index of the first of `ends` from k on outside brackets (len(tokens) if none)."""
    depth = 0
    while k < len(tokens):
        if tokens[k].text in "([{":
            depth += 1
        elif tokens[k].text in ")]}":
            depth -= 1
        elif tokens[k].text in ends and depth == 0:
            return k
        k += 1
    return k


_CLOSE = {"(": ")", "[": "]", "{": "}"}


def _closing(tokens, k) -> int:
    """Index of the bracket closing the one at k (a parenthesis, [ or {)."""
    opening = tokens[k].text
    depth = 0
    for j in range(k, len(tokens)):
        if tokens[j].text == opening:
            depth += 1
        elif tokens[j].text == _CLOSE[opening]:
            depth -= 1
            if depth == 0:
                return j
    return len(tokens)


def _numeric_arguments(tokens) -> dict:
    values, k = {}, 0
    while k + 2 < len(tokens):
        if tokens[k].kind == "ident" and tokens[k + 1].text == "=":
            sign, j = 1.0, k + 2
            if tokens[j].text in ("-", "+"):
                sign, j = (-1.0 if tokens[j].text == "-" else 1.0), j + 1
            if j < len(tokens) and tokens[j].kind == "number":
                values[tokens[k].text] = sign * float(tokens[j].text)
            k = j
        k += 1
    return values


def _string(text: str) -> str:
    return text[1:-1].replace('\\"', '"').replace("\\\\", "\\")


def _relative(path: str) -> str:
    relative = os.path.relpath(path) if os.path.isabs(path) else path
    return path if relative.startswith("..") else relative
