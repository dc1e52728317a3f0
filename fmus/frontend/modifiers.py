"""The bindings and the start and fixed attributes of the flat model checked against the
modifications of the Modelica source, merged as MLS 7.2.3 says: attribute by attribute, the
outer modification first.

rumoca 0.10.2 merges them wrongly, without a message, where an extends-clause modifies an
element two levels down: `extends First(inertia2(phi(start = 1)))` replaces First's whole
`inertia2(phi(fixed = true, start = 0))` instead of its start only (fixed is lost, or taken
from the declaration of phi), `extends A(c(b(p = 1)))` loses A's `c(b(q = 5))` (q is bound
to its declaration's value), and the dotted form `extends First(inertia2.phi(start = 1))` is
overridden by First's inner one.

This module walks the source text (source_index.py) along each variable's instance path: in
every class, the modifications of the extends-clauses that lead to the component's
declaration, then the declaration's own; the first modification of the attribute found is the
one that applies.  Where rumoca's binding or start is absent or comes from a modification that
one overrides (its source span lies in that modification), it is restored from the source if
the modification is a literal, and the model is refused otherwise, naming the variable and
the rule.  rumoca's fixed carries no source span: it is compared with the value of the
modification that applies, a literal or a parameter bound to one; where that value is not
known, rumoca's is accepted only if no other modification (nor its absence) can have given it.
Where the walk cannot follow the source (a class it cannot find, a redeclaration, an array of
components) the variable is not checked; attributes given by a type (`type T = Real(start =
1)`) are not part of the walk.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field

from ..errors import ModelError
from .source_index import _PREFIXES as _CLASS_PREFIXES
from .source_index import SourceIndex, _relative, _statement_end

# The binding (`= expression`) first: a parameter's restored binding is the value that a
# `fixed = parameter` of the same model is evaluated with.
ATTRIBUTES = ("binding", "start", "fixed")
_PREFIXES = {"parameter", "constant", "discrete", "input", "output", "flow", "stream", "inner",
             "outer", "replaceable", "redeclare", "final", "each"}
_SECTIONS = {"equation", "algorithm", "initial", "external"}


@dataclass
class Mod:
    """A modification: its arguments by element name, the tokens [first, last) of its value
    (`= expression`) in `info`, and whether it redeclares an element."""
    args: dict = field(default_factory=dict)
    value: tuple | None = None       # (ClassInfo, first, last)
    redeclares: bool = False

    def lookup(self, path: list, attribute: str):
        """The value of the modification of `attribute` of the element at `path` (the
        binding: the element's own value)."""
        node = self
        for name in path + ([] if attribute == "binding" else [attribute]):
            node = node.args.get(name)
            if node is None:
                return None
        return node.value


@dataclass
class Component:
    type_name: str
    mod: Mod
    replaceable: bool
    token: int | None = None     # the index of its name in the file's tokens


@dataclass
class Elements:
    components: dict = field(default_factory=dict)
    extends: list = field(default_factory=list)     # [(base class name, Mod)]
    imports: dict = field(default_factory=dict)     # short name -> full name
    wildcards: list = field(default_factory=list)   # the packages of `import A.B.*`


class _Unknown(Exception):
    """The walk cannot follow the source (the variable is not checked)."""


class Sources:
    """The class definitions of the model's package and of the top-level packages on
    MODELICAPATH, parsed into elements on first use."""

    def __init__(self, index: SourceIndex):
        self.indexes = [index]
        self._roots: dict = {}
        self._elements: dict = {}
        self._found: dict = {}
        self._resolved: dict = {}

    def find(self, name: str):
        if name not in self._found:
            self._found[name] = self._find(name)
        return self._found[name]

    def _find(self, name: str):
        for index in self.indexes:
            info = index.find(name, everywhere=False)
            if info is not None:
                return info
        top = name.split(".")[0]
        if top not in self._roots:
            self._roots[top] = None
            for folder in filter(None, os.environ.get("MODELICAPATH", "").split(os.pathsep)):
                for path in (os.path.join(folder, top, "package.mo"),
                             os.path.join(folder, top + ".mo")):
                    if os.path.isfile(path):
                        self._roots[top] = SourceIndex.of(path)
                        break
                if self._roots[top] is not None:
                    break
        index = self._roots[top]
        return index.find(name, everywhere=False) if index is not None else None

    def elements(self, info) -> Elements:
        if info.name not in self._elements:
            self._elements[info.name] = _parse_elements(info)
        return self._elements[info.name]

    def resolve(self, name: str, scope):
        """The class a type name refers to from class `scope` (MLS 5.3: the enclosing
        classes innermost first, their imports, then the top level)."""
        key = (name, scope.name)
        if key not in self._resolved:
            self._resolved[key] = self._resolve(name, scope)
        return self._resolved[key]

    def _resolve(self, name: str, scope):
        name = name.lstrip(".")
        first, _, rest = name.partition(".")
        parts = scope.name.split(".")
        for k in range(len(parts), 0, -1):
            enclosing = ".".join(parts[:k])
            candidate = self.find(f"{enclosing}.{name}")
            if candidate is not None:
                return candidate
            info = self.find(enclosing)
            if info is not None:
                elements = self.elements(info)
                imported = elements.imports.get(first)
                if imported is not None:
                    found = self.find(imported + ("." + rest if rest else ""))
                    if found is not None:
                        return found
                for package in elements.wildcards:
                    found = self.find(f"{package}.{name}")
                    if found is not None:
                        return found
        return self.find(name)


def check(variables: dict, model_name: str, index: SourceIndex, span_file) -> dict:
    """{variable: {attribute: rumoca node}} of the start and fixed attributes to restore in
    rumoca's flat variables (a literal of the source where rumoca's differs).  span_file(span)
    is the path of the file a rumoca source span is in.  Raises ModelError where the attribute
    that applies is not a literal."""
    sources = Sources(index)
    model = sources.find(model_name)
    if model is None:
        return {}
    candidates = {}
    for name in variables:
        if "[" not in name:
            try:
                candidates[name] = _candidates(sources, model, name.split("."))
            except _Unknown:
                pass
    restored = {}
    for attribute in ATTRIBUTES:
        for name, found in candidates.items():
            if found[attribute]:
                node = _restored(name, variables, restored, attribute, found[attribute],
                                 span_file)
                if node is not None:
                    restored.setdefault(name, {})[attribute] = node
    return restored


def in_expandable_connectors(names: list, model_name: str, index: SourceIndex) -> list:
    """The variables among `names` (flat names) that are elements of a component whose class
    is an expandable connector (MLS 9.1.3), found by walking the source text along their
    instance paths; a variable whose walk cannot follow the source is not among them."""
    sources = Sources(index)
    model = sources.find(model_name)
    if model is None:
        return []
    found = []
    for name in names:
        cls = model
        try:
            for part in name.split(".")[:-1]:
                if "[" in part:
                    raise _Unknown
                _, component, declaring = _component(sources, cls, part, set())
                cls = sources.resolve(component.type_name, declaring)
                if cls is None or component.replaceable:
                    raise _Unknown
                if _prefixed(cls, "expandable"):
                    found.append(name)
                    break
        except _Unknown:
            continue
    return found


def _prefixed(info, prefix: str) -> bool:
    """Whether class `info`'s definition has `prefix` before its class keyword
    (`expandable connector`, `partial model`)."""
    k = info.keyword - 1
    while k >= 0 and info.tokens[k].kind == "ident" and info.tokens[k].text in _CLASS_PREFIXES:
        if info.tokens[k].text == prefix:
            return True
        k -= 1
    return False


def external_object(model_name: str, index: SourceIndex):
    """(instance name, class name, "file:line" of its declaration) of a component of the
    model whose class is an external object (a class that extends ExternalObject, MLS 12.9.7),
    found by walking the source text; None if there is none or the walk cannot tell."""
    sources = Sources(index)
    model = sources.find(model_name)
    inside: dict = {}

    def search(cls, depth):
        """(relative instance name, class name, declaring class, Component) or None."""
        if cls.name in inside:
            return inside[cls.name]
        inside[cls.name] = None   # while searching: a class that contains itself adds nothing
        result = None
        if depth < 40:
            for name, component, declaring in _components(sources, cls, set()):
                found = sources.resolve(component.type_name, declaring)
                if found is None:
                    continue
                if _extends_external_object(sources, found, set()):
                    result = (name, found.name, declaring, component)
                else:
                    deeper = search(found, depth + 1)
                    if deeper is not None:
                        result = (f"{name}.{deeper[0]}",) + deeper[1:]
                if result is not None:
                    break
        inside[cls.name] = result
        return result

    if model is None:
        return None
    try:
        found = search(model, 0)
    except _Unknown:
        return None
    if found is None:
        return None
    instance, class_name, declaring, component = found
    where = _relative(declaring.path)
    if component.token is not None:
        where += f":{declaring.line(declaring.tokens[component.token])}"
    return instance, class_name, where


def _components(sources: Sources, cls, seen: set):
    """(name, Component, declaring class) of the components of cls and of the classes it
    extends."""
    if cls.name in seen:
        return
    seen.add(cls.name)
    try:
        elements = sources.elements(cls)
    except _Unknown:
        return
    for name, component in elements.components.items():
        yield name, component, cls
    for base_name, _ in elements.extends:
        base = sources.resolve(base_name, cls)
        if base is not None:
            yield from _components(sources, base, seen)


def _extends_external_object(sources: Sources, cls, seen: set) -> bool:
    if cls.name in seen:
        return False
    seen.add(cls.name)
    try:
        extends = sources.elements(cls).extends
    except _Unknown:
        return False
    for base_name, _ in extends:
        if base_name.lstrip(".") == "ExternalObject":
            return True
        base = sources.resolve(base_name, cls)
        if base is not None and _extends_external_object(sources, base, seen):
            return True
    return False


def _candidates(sources: Sources, model, path: list) -> dict:
    """{attribute: [((ClassInfo, first, last), scope), ...]} the modifications of the
    attribute of the variable at `path` in the model, outermost first, each with the instance
    name of the class it is written in ("" for the model)."""
    found = {a: [] for a in ATTRIBUTES}
    cls = model
    for level, part in enumerate(path):
        mods, component, declaring = _component(sources, cls, part, set())
        if any(m.redeclares for m in mods):
            raise _Unknown
        rest = path[level + 1:]
        scope = ".".join(path[:level])
        for m in mods:
            for attribute in ATTRIBUTES:
                value = m.lookup(rest, attribute)
                if value is not None:
                    found[attribute].append((value, scope))
        if level + 1 < len(path):
            if component.replaceable:
                raise _Unknown
            cls = sources.resolve(component.type_name, declaring)
            if cls is None:
                raise _Unknown
    return found


def _component(sources: Sources, cls, name: str, seen: set):
    """(the modifications of component `name` of class cls, outermost first: those of the
    extends-clauses down to its declaration, then the declaration's; the Component; the class
    that declares it).  Raises _Unknown if it cannot be found."""
    if cls.name in seen:
        raise _Unknown
    seen = seen | {cls.name}
    elements = sources.elements(cls)
    if name in elements.components:
        component = elements.components[name]
        return [component.mod], component, cls
    for base_name, mod in elements.extends:
        base = sources.resolve(base_name, cls)
        if base is None:
            raise _Unknown
        try:
            mods, component, declaring = _component(sources, base, name, seen)
        except _NotHere:
            continue
        return ([mod.args[name]] if name in mod.args else []) + mods, component, declaring
    raise _NotHere


class _NotHere(_Unknown):
    """The component is not declared in this class or the classes it extends."""


def _restored(name, variables, restored, attribute, found, span_file):
    """The rumoca node that restores `attribute` of variable `name`, or None if rumoca's is
    the one that applies.  found: the modifications of the attribute, outermost first, with
    their scopes; restored: the attributes restored so far.  Raises ModelError if the one that
    applies cannot be restored."""
    var = variables[name]
    winner = found[0][0]
    if attribute == "fixed":
        value = var.get("fixed")
        if isinstance(value, list):
            value = any(bool(v) for v in value) if value else None
        applies = _evaluated(found[0], variables, restored)
        if applies is None:
            # rumoca's value is the one that applies only if no other source can have given it
            others = [_evaluated(other, variables, restored) for other in found[1:]]
            if value is None or any(other is None or other == value for other in others):
                _refuse(name, attribute, winner)
            return None
        if not isinstance(applies, bool):
            return None
        parameter = "Parameter" in str(var.get("variability"))
        if value == applies or (value is None and not applies and not parameter):
            return None
        return [applies]
    node = var.get(attribute)
    if node is not None:
        span = _span(node)
        if span is None or _inside(span, winner, span_file):
            return None
        if not any(_inside(span, other, span_file) for other, _ in found[1:]):
            return None   # from elsewhere (a type, a binding): not this check's business
    literal = _literal(winner)
    if literal is None:
        _refuse(name, attribute, winner)
    return _node(literal)


def _node(literal):
    """The rumoca Literal node of a Boolean or number."""
    if isinstance(literal, bool):
        return {"Literal": {"value": {"Boolean": literal}}}
    if isinstance(literal, int):
        return {"Literal": {"value": {"Integer": literal}}}
    return {"Literal": {"value": {"Real": literal}}}


def _evaluated(candidate, variables, restored):
    """The value of a modification that is a literal or the name of a parameter or constant
    whose binding is a literal (as restored, if it was); None if it is anything else."""
    value, scope = candidate
    literal = _literal(value)
    if literal is not None:
        return literal
    info, first, last = value
    tokens = info.tokens[first:last]
    if not tokens or any(t.kind != ("ident" if k % 2 == 0 else "op") or
                         (k % 2 == 1 and t.text != ".") for k, t in enumerate(tokens)) \
            or len(tokens) % 2 == 0:
        return None
    name = (scope + "." if scope else "") + "".join(t.text for t in tokens)
    var = variables.get(name)
    if var is None or not any(kind in str(var.get("variability"))
                              for kind in ("Parameter", "Constant")):
        return None
    binding = restored.get(name, {}).get("binding", var.get("binding"))
    if not isinstance(binding, dict) or list(binding) != ["Literal"]:
        return None
    (kind, number), = binding["Literal"]["value"].items()
    return bool(number) if kind == "Boolean" else number


def _refuse(name, attribute, winner):
    info, first, _ = winner
    raise ModelError(
        f"{_relative(info.path)}:{info.line(info.tokens[first])}: {name}: rumoca {_rumoca_version()} "
        f"drops or overrides the modification "
        f"{'' if attribute == 'binding' else attribute + ' '}= {_text(winner)}, which applies "
        f"(MLS 7.2.3: modifications are merged attribute by attribute, the outer one first); "
        f"the exporter restores a literal (or, for fixed, a parameter bound to one) only: write "
        f"the modification with the component's declaration, or as a literal")


def _rumoca_version():
    import rumoca
    return rumoca.version()


def _text(value) -> str:
    info, first, last = value
    return " ".join(t.text for t in info.tokens[first:last])


def _literal(value):
    """The value of a Boolean or number literal (with a sign), else None."""
    info, first, last = value
    tokens = [t for t in info.tokens[first:last]]
    if len(tokens) == 1 and tokens[0].text in ("true", "false"):
        return tokens[0].text == "true"
    sign = 1
    if len(tokens) == 2 and tokens[0].text in ("-", "+"):
        sign = -1 if tokens[0].text == "-" else 1
        tokens = tokens[1:]
    if len(tokens) == 1 and tokens[0].kind == "number":
        text = tokens[0].text
        number = float(text) if any(c in text for c in ".eE") else int(text)
        return sign * number
    return None


def _span(node):
    """The source span of a rumoca expression's top node."""
    if not isinstance(node, dict) or len(node) != 1:
        return None
    (body,) = node.values()
    return body.get("span") if isinstance(body, dict) else None


def _inside(span, value, span_file) -> bool:
    """Whether a rumoca span lies in the tokens of a modification's value."""
    info, first, last = value
    path = span_file(span)
    if path is None or os.path.realpath(path) != os.path.realpath(info.path):
        return False
    start = _byte(info.text, info.tokens[first].start)
    end_token = info.tokens[last - 1]
    end = _byte(info.text, end_token.start + len(end_token.text))
    return start <= span.get("start", -1) < end


def _byte(text: str, offset: int) -> int:
    return offset if text.isascii() else len(text[:offset].encode())


# ---- the elements of a class, from its tokens -------------------------------------------

class _Tokens(list):
    """A class's own tokens (its nested class definitions left out, with their prefixes), and
    for each its index in the file's token list (a modification's value is kept as those)."""

    def __init__(self, info):
        nested = {a: b for a, b in info.nested}
        own, k = [], info.first
        while k < info.last:
            if k in nested:
                while own and own[-1][1].text in _PREFIXES | {"encapsulated", "partial"}:
                    own.pop()
                k = nested[k]
                continue
            own.append((k, info.tokens[k]))
            k += 1
        super().__init__(t for _, t in own)
        self.info = info
        self.indices = [n for n, _ in own]

    def value(self, first: int, end: int):
        """The modification value of own tokens [first, end)."""
        return (self.info, self.indices[first], self.indices[end - 1] + 1)


def _parse_elements(info) -> Elements:
    tokens = _Tokens(info)
    elements = Elements()
    if tokens and tokens[0].text == "=":   # a short class definition: as an extends-clause
        k = 1
        try:
            while tokens[k].text in _PREFIXES:
                k += 1
            _extends(tokens, k, elements)
        except (IndexError, ValueError):
            raise _Unknown from None   # a form this reader does not follow
        return elements
    k = 1 if tokens and tokens[0].kind == "string" else 0
    in_section = False
    while k < len(tokens):
        text = tokens[k].text
        if text in ("public", "protected"):
            in_section = False
            k += 1
            continue
        in_section = in_section or text in _SECTIONS
        end = _statement_end(tokens, k)
        if not in_section and text != "annotation":
            try:
                _element(tokens, k, end, elements)
            except (IndexError, ValueError):
                pass   # an element this reader does not follow: not used for the check
        k = end + 1
    return elements


def _extends(tokens, k, elements: Elements):
    base, k = _name(tokens, k)
    if tokens[k].text == "[":
        k = _skip(tokens, k)
    mod = _class_modification(tokens, k)[0] if tokens[k].text == "(" else Mod()
    elements.extends.append((base, mod))


def _element(tokens, k, end, elements: Elements):
    """The element of own tokens [k, end) (end: its `;`)."""
    if tokens[k].text == "import":
        _import(tokens[k + 1:end], elements)
        return
    if tokens[k].text == "extends":
        _extends(tokens, k + 1, elements)
        return
    replaceable = False
    while tokens[k].text in _PREFIXES:
        replaceable = replaceable or tokens[k].text in ("replaceable", "redeclare")
        k += 1
    type_name, k = _name(tokens, k)
    if tokens[k].text == "[":
        k = _skip(tokens, k)
    while k < end:
        if tokens[k].kind != "ident":
            return
        name, name_at = tokens[k].text, k
        k += 1
        if tokens[k].text == "[":
            k = _skip(tokens, k)
        mod = Mod()
        if tokens[k].text == "(":
            mod, k = _class_modification(tokens, k)
        elif tokens[k].text in ("=", ":="):   # the declaration's binding
            value_end = _argument_end(tokens, k + 1, top=True)
            mod.value = tokens.value(k + 1, value_end)
            k = value_end
        elements.components[name] = Component(type_name, mod, replaceable,
                                              tokens.indices[name_at])
        depth = 0
        while k < end and not (depth == 0 and tokens[k].text == ","):
            depth += tokens[k].text in "([{"
            depth -= tokens[k].text in ")]}"
            k += 1
        k += 1


def _import(tokens, elements: Elements):
    if len(tokens) > 1 and tokens[1].text == "=":
        full, _ = _name(tokens, 2)
        elements.imports[tokens[0].text] = full
        return
    full, k = _name(tokens, 0)
    if k == len(tokens):   # import A.B.C: C
        elements.imports[full.rsplit(".", 1)[-1]] = full
    elif [t.text for t in tokens[k:]] in ([".", "*"], [".*"]):   # import A.B.*
        elements.wildcards.append(full)
    elif k + 1 < len(tokens) and tokens[k].text == "." and tokens[k + 1].text == "{":
        for token in tokens[k + 2:]:   # import A.B.{C, D}
            if token.kind == "ident":
                elements.imports[token.text] = f"{full}.{token.text}"


def _name(tokens, k):
    """A dotted name at k: (the name, the index after it)."""
    parts = []
    if tokens[k].text == ".":
        k += 1
    while k < len(tokens) and tokens[k].kind == "ident":
        parts.append(tokens[k].text)
        k += 1
        if k + 1 < len(tokens) and tokens[k].text == "." and tokens[k + 1].kind == "ident":
            k += 1
            continue
        break
    if not parts:
        raise ValueError("no name")
    return ".".join(parts), k


def _skip(tokens, k):
    """The index after the bracketed group opening at k."""
    depth = 0
    while k < len(tokens):
        depth += tokens[k].text in "([{"
        depth -= tokens[k].text in ")]}"
        k += 1
        if depth == 0:
            return k
    return k


def _class_modification(tokens, k, top=True):
    """The modification `( arguments ) [= expression]` at k: (Mod, index after it).  top: of
    a declaration (its expression ends at `,` or `;`), else of an argument of a modification
    (it ends at `,` or `)`)."""
    mod = Mod()
    k += 1
    while tokens[k].text != ")":
        while tokens[k].text in ("each", "final"):
            k += 1
        if tokens[k].text in ("redeclare", "replaceable"):
            mod.redeclares = True
            k = _argument_end(tokens, k)
        else:
            name, k = _name(tokens, k)
            inner = Mod()
            if tokens[k].text == "(":
                inner, k = _class_modification(tokens, k, top=False)
            if tokens[k].text in ("=", ":="):
                end = _argument_end(tokens, k + 1)
                inner.value = tokens.value(k + 1, end)
                k = end
            while tokens[k].kind == "string":
                k += 1
            _merge(mod, name.split("."), inner)
        if tokens[k].text == ",":
            k += 1
        elif tokens[k].text != ")":
            raise ValueError("not a modification")
    k += 1
    if k < len(tokens) and tokens[k].text in ("=", ":="):
        end = _argument_end(tokens, k + 1, top=top)
        mod.value = tokens.value(k + 1, end)
        k = end
    return mod, k


def _merge(mod: Mod, path: list, inner: Mod):
    """Enters `a.b.c(...)` as a(b(c(...))), merging with earlier arguments of the same names."""
    for name in path[:-1]:
        mod = mod.args.setdefault(name, Mod())
    existing = mod.args.get(path[-1])
    if existing is None:
        mod.args[path[-1]] = inner
        return
    for key, value in inner.args.items():
        existing.args.setdefault(key, value)
    existing.value = existing.value or inner.value
    existing.redeclares = existing.redeclares or inner.redeclares


def _argument_end(tokens, k, top=False):
    """The index of the `,` or `)` that ends the argument whose expression starts at k (or,
    top: of the `,` or `;` that ends a declaration, or its comment)."""
    depth = 0
    while k < len(tokens):
        text = tokens[k].text
        if depth == 0 and (text in (",", ";") if top else text in (",", ")")):
            return k
        if depth == 0 and top and (tokens[k].kind == "string" or text == "annotation"):
            return k
        if depth == 0 and text in ")]}":
            return k   # the bracket that encloses the expression
        depth += text in "([{"
        depth -= text in ")]}"
        k += 1
    return k
