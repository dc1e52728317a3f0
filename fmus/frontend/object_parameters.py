"""Parameters bound to a function of an external object, given to rumoca as parameters computed
by the initialization.

rumoca 0.10.2 counts the binding of a parameter whose expression calls a function of an
external object (MLS 12.9.7) as an equation of the model, and the parameter as no unknown: the
MSL's `Clutch`, `Brake`, `OneWayClutch` and `LossyGear` bind `final parameter Real mu0 =
getTable1DValueNoDer2(tableID, 1, 0)` to their friction table, so every model with one is
"unbalanced" by one equation per such parameter, and with the count padded rumoca's DAE
construction fails ("expression shape mismatch").  Written as MLS 8.6's parameter with
`fixed = false` and the initial equation `p = binding`, rumoca takes it, and the value is the
same: the binding, evaluated once the object exists, before the simulation starts.

So the copy of the library files rumoca is given (`libraries.Subset`) has each such
declaration written that way, in place:

    final parameter Real mu0 = <binding> "description";
->  final parameter Real mu0(fixed = false) "description"; initial equation mu0 = <binding>; protected

(the section it was in opened again after it), with no line added or removed, so that every
location rumoca and the exporter report is the original file's line.  Only a declaration of
one component whose binding names an external object declared in the same class is
rewritten; anything else is left as it is (and rumoca's message stands).
"""
from __future__ import annotations

from .modifiers import _PREFIXES, _SECTIONS
from .source_index import SourceIndex, _closing, _statement_end, code_version

# The parse cache's key covers this module's code: a changed rewrite is a new flat model.
VERSION = code_version(__file__)


def rewrite(path: str, text: str, object_classes: set) -> tuple[str, list]:
    """The text of the Modelica file `path` with every parameter bound to a function of an
    external object (a component of a class whose last name is in object_classes, declared
    in the same class) computed by an initial equation instead (the module's docstring), and
    the full names of the parameters rewritten; (text, []) where there is none."""
    index = SourceIndex([])
    index._index(path, text)
    edits, rewritten = [], []
    for info in index.classes.values():
        for visibility, first, last, declaration, binding_end in _object_bound_parameters(
                info, object_classes):
            edits.append((info.tokens[first].start, info.tokens[last].start + 1,
                          _computed_by_initialisation(info, first, last, declaration,
                                                      binding_end, visibility)))
            rewritten.append(f"{info.name}.{declaration[2]}")
    for start, end, replacement in sorted(edits, reverse=True):
        text = text[:start] + replacement + text[end:]
    return text, rewritten


def _statements(info):
    """(visibility, first token, last token (the `;`)) of each statement of the class's
    element lists, its nested classes left out."""
    own = list(info.own_tokens())
    visibility, in_elements, k = "public", True, 0
    if own and own[0][1].kind == "string":   # the class's description
        k = 1
    while k < len(own):
        index, token = own[k]
        if token.text in ("public", "protected"):
            visibility, in_elements = token.text, True
            k += 1
            continue
        if token.text in _SECTIONS or token.text == "annotation":
            in_elements = False
        end = _statement_end(info.tokens, index)
        if in_elements:
            yield visibility, index, end
        while k < len(own) and own[k][0] <= end:
            k += 1


def _declaration(tokens, first, last):
    """(prefixes, type's last name, component name, index of the name, index of its
    modification's `(` or None, index of `=` or None) of the declaration tokens[first..last],
    or None if it is not a declaration of one component."""
    k, prefixes = first, set()
    while k < last and tokens[k].text in _PREFIXES:
        prefixes.add(tokens[k].text)
        k += 1
    if k >= last or tokens[k].kind != "ident" or tokens[k].text in ("extends", "import"):
        return None
    type_name = tokens[k].text
    k += 1
    while k + 1 < last and tokens[k].text == "." and tokens[k + 1].kind == "ident":
        type_name = tokens[k + 1].text
        k += 2
    if k < last and tokens[k].text == "[":
        k = _closing(tokens, k) + 1
    if k >= last or tokens[k].kind != "ident":
        return None
    name_at = k
    k += 1
    if k < last and tokens[k].text == "[":
        k = _closing(tokens, k) + 1
    modification = None
    if k < last and tokens[k].text == "(":
        modification = k
        k = _closing(tokens, k) + 1
    equals = k if k < last and tokens[k].text == "=" else None
    depth = 0
    for j in range(k, last):   # a second component (`p = a, q = b`): not one declaration
        depth += tokens[j].text in "([{"
        depth -= tokens[j].text in ")]}"
        if depth == 0 and tokens[j].text == ",":
            return None
    return prefixes, type_name, tokens[name_at].text, name_at, modification, equals


def _object_bound_parameters(info, object_classes):
    """(visibility, first token, last token, _declaration's tuple, the index of the token after
    the binding) of each declaration of the class to rewrite."""
    tokens, declarations = info.tokens, []
    for visibility, first, last in _statements(info):
        found = _declaration(tokens, first, last)
        if found is not None:
            declarations.append((visibility, first, last, found))
    objects = {name for _, _, _, (_, type_name, name, *_) in declarations
               if type_name in object_classes}
    if not objects:
        return
    for visibility, first, last, declaration in declarations:
        prefixes, type_name, _, _, modification, equals = declaration
        if "parameter" not in prefixes or equals is None or type_name in object_classes:
            continue
        binding_end = _binding_end(tokens, equals + 1, last)
        if not any(t.kind == "ident" and t.text in objects for t in tokens[equals + 1:binding_end]):
            continue
        if modification is not None and any(t.text == "fixed" for t in
                                            tokens[modification:_closing(tokens, modification)]):
            continue
        yield visibility, first, last, declaration, binding_end


def _binding_end(tokens, k, last) -> int:
    """Index of the first token after the binding expression starting at k: the description
    string or the annotation at depth 0, or the `;`."""
    depth = 0
    for j in range(k, last):
        depth += tokens[j].text in "([{"
        depth -= tokens[j].text in ")]}"
        if depth == 0 and (tokens[j].kind == "string" or tokens[j].text == "annotation"):
            return j
    return last


def _computed_by_initialisation(info, first, last, declaration, binding_end, visibility) -> str:
    """The replacement of the declaration tokens[first..last] (`declaration` as _declaration
    gives it, its binding ending before token binding_end): the parameter with fixed = false,
    the initial equation of its binding, the section reopened; as many line breaks as before."""
    text, tokens = info.text, info.tokens
    start, end = tokens[first].start, tokens[last].start + 1
    _, _, name, name_at, modification, equals = declaration
    head_end = tokens[name_at].start + len(tokens[name_at].text)
    if modification is None:
        declared = text[start:head_end] + text[head_end:tokens[equals].start].rstrip() + \
            "(fixed = false)"
    else:
        declared = text[start:tokens[modification].start + 1] + "fixed = false, " + \
            text[tokens[modification].start + 1:tokens[equals].start].rstrip()
    tail = text[tokens[binding_end].start:tokens[last].start].strip() if binding_end < last else ""
    binding = text[tokens[equals + 1].start:tokens[binding_end - 1].start +
                   len(tokens[binding_end - 1].text)]
    replacement = (f"{declared}{' ' + tail if tail else ''}; initial equation {name} = {binding}; "
                   f"{visibility}")
    return replacement + "\n" * (text.count("\n", start, end) - replacement.count("\n"))
