"""Encapsulated classes that the class enclosing them extends, given to rumoca inlined.

rumoca 0.10.2 refuses, in a class C that extends an encapsulated class N nested in C, N's
references to the members N has by its own extends ("reference to non-constant variable 's'
from a lexically nested class is not allowed (MLS 5.3.1)"), though MLS 5.3.1 finds them in N
itself: Modelica.Mechanics.Translational.Components.MassWithStopAndFriction, whose nested
PartialFrictionWithStop extends PartialRigid (s, L), kept Translational.Examples.Friction and
HeatLosses from building.  Where C has `extends N;` (no modification) and mentions N nowhere
else, and no name that N imports by a qualified name is used in C outside N, the copy of the library files rumoca
is given has, in place and without a line added, N's elements and sections as C's own: the
`extends N;`, N's prefixes, name and description and N's annotation blanked out, and `end N;`
written as `public` (what C declares after N stays public).  N being encapsulated, every name
in it is found in N, its imports or its base classes, and so in C, which now holds them all; its
elements were C's by the extends before.  Any other shape is left as it is (and rumoca's
message stands); a reference to C.N from another class fails in rumoca, loudly, since N is gone.
"""
from __future__ import annotations

from .source_index import _PREFIXES, SourceIndex, code_version

# The parse cache's key covers this module's code: a changed rewrite is a new flat model.
VERSION = code_version(__file__)


def rewrite(path: str, text: str) -> tuple[str, list]:
    """The text of the Modelica file `path` with every nested class of the shape above inlined
    into the class that extends it (the module's docstring), and the full names of those
    classes; (text, []) where there is none."""
    index = SourceIndex([])
    index._index(path, text)
    edits, inlined = [], []
    for info in index.classes.values():
        parent = index.classes.get(info.name.rpartition(".")[0])
        if parent is None or info.last + 2 >= len(info.tokens) \
                or info.tokens[info.last + 2].text != ";":   # no `end N;`
            continue
        found = _inlinable(parent, info)
        if found is not None:
            edits += found
            inlined.append(info.name)
    for start, end, replacement in sorted(edits, reverse=True):
        text = text[:start] + _blank(text[start:end]) + replacement + text[end:]
    return text, inlined


def _blank(text: str) -> str:
    """text with everything but its line breaks turned into spaces."""
    return "".join(c if c in "\r\n" else " " for c in text)


def _inlinable(parent, info):
    """The edits (start, end, replacement) that inline the nested class `info` into `parent`,
    or None where it is not of the shape of the module's docstring."""
    tokens, short = info.tokens, info.name.rpartition(".")[2]
    k = info.keyword
    first = k
    while first > 0 and tokens[first - 1].text in _PREFIXES:
        first -= 1
    if "encapsulated" not in {tokens[j].text for j in range(first, k)}:
        return None
    own = [(j, t) for j, t in parent.own_tokens()]
    uses = [j for j, t in own if t.text == short]
    if len(uses) != 1:
        return None
    u = uses[0]
    if not (u >= 1 and tokens[u - 1].text == "extends" and u + 1 < len(tokens)
            and tokens[u + 1].text == ";"):
        return None
    imported = _imported_names(info)
    if any(t.text in imported for j, t in own if j != u):
        return None
    body = info.first              # after the name: the description, if any
    if body < info.last and tokens[body].kind == "string":
        while body + 1 < info.last and tokens[body + 1].text == "+" and \
                tokens[body + 2].kind == "string":
            body += 2
        body += 1
    edits = [(tokens[u - 1].start, tokens[u + 1].start + 1, ""),
             (tokens[first].start, tokens[body].start, "")]
    annotation = _own_annotation(info)
    if annotation is not None:
        edits.append(annotation)
    edits.append((tokens[info.last].start, tokens[info.last + 2].start + 1, "public"))
    return edits


def _imported_names(info) -> set:
    """The names the class's own import clauses make visible that lookup in the enclosing
    class might find otherwise: the last identifier of a qualified import, or its alias (an
    `import Modelica;` names the top-level class, which lookup finds as well)."""
    names, clause = set(), None
    for _, t in info.own_tokens():
        if t.text == "import":
            clause = []
        elif clause is not None:
            if t.text == ";":
                if len(clause) > 1:
                    names.add(clause[0] if clause[1] == "=" else clause[-1])
                clause = None
            else:
                clause.append(t.text)
    return names


def _own_annotation(info):
    """(start, end, "") of the class's own annotation clause (its last element, `annotation(
    ...);` before its end), or None."""
    own = [j for j, _ in info.own_tokens()]
    tokens = info.tokens
    if len(own) < 4 or tokens[own[-1]].text != ";" or tokens[own[-2]].text != ")":
        return None
    depth, j = 0, len(own) - 2
    while j >= 0:           # back to the parenthesis that opens the annotation's argument
        text = tokens[own[j]].text
        depth += (text == ")") - (text == "(")
        if depth == 0:
            break
        j -= 1
    if j < 1 or tokens[own[j - 1]].text != "annotation":
        return None
    return tokens[own[j - 1]].start, tokens[own[-1]].start + 1, ""
