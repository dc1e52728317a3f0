"""What the translator's modules share: rumoca's node tags and spans, the translation context,
the operator tables, and small helpers on `ir` expressions."""
from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass

from .. import ir
from ..errors import ModelError
from .source_index import tokenize

_BINARY_OPS = {
    "Add": "+", "Sub": "-", "Mul": "*", "Div": "/", "Exp": "^",
    "DotAdd": "+", "DotSub": "-", "DotMul": "*", "DotDiv": "/", "DotExp": "^",
    "AddElem": "+", "SubElem": "-", "MulElem": "*", "DivElem": "/", "ExpElem": "^",
    "And": "and", "Or": "or",
}
_RELATIONS = {"Lt": "<", "Le": "<=", "Gt": ">", "Ge": ">=", "Eq": "==", "Neq": "<>"}
# Array functions expanded into elements by arrays.py (rumoca expands sum and product of
# variables itself, but not of expressions).
_ARRAY_BUILTINS = {"Sum", "Product", "Min", "Max", "Fill", "Zeros", "Ones", "Identity",
                   "Linspace", "Cat", "Transpose", "Diagonal", "Cross", "OuterProduct"}
# Operators of events and time: translated by Translator.event_builtin.
_EVENT_BUILTINS = {"Initial", "Terminal", "Edge", "Change", "Sample", "Delay"}
_CLOCKED = {"Clock", "Hold", "Previous", "SubSample", "SuperSample", "ShiftSample",
            "BackSample", "NoClock", "Interval", "FirstTick"}
_MATH = {"Abs", "Sign", "Sqrt", "Sin", "Cos", "Tan", "Asin", "Acos", "Atan", "Atan2", "Sinh",
         "Cosh", "Tanh", "Exp", "Log", "Log10", "Min", "Max", "Floor", "Ceil", "Integer",
         "Div", "Mod", "Rem"}


class OutOfRange(ModelError):
    """A subscript out of range: an error only where the expression is evaluated, so an
    if-expression drops a branch that raises it when the branch is never taken."""


class Sources:
    """Maps rumoca's source ids and byte offsets to file:line."""

    def __init__(self, files):
        self._files = {fid: (path, text) for fid, path, text in files}

    def location(self, span) -> ir.Location | None:
        if not span or span.get("source") not in self._files:
            return None
        path, text = self._files[span["source"]]
        line = text.encode()[: span.get("start", 0)].count(b"\n") + 1
        relative = os.path.relpath(path) if os.path.isabs(path) else path
        return ir.Location(path if relative.startswith("..") else relative, line)

    def paths(self):
        return [p for p, _ in self._files.values()]

    def file_of(self, span) -> str | None:
        """The path of the file a span is in."""
        found = self._files.get(span.get("source")) if span else None
        return found[0] if found else None

    def file_text(self, span) -> str | None:
        """The text of the file a span is in (None if it is not known)."""
        found = self._files.get(span.get("source")) if span else None
        return found[1] if found else None

    def text(self, span) -> str | None:
        """The source text a span covers (None if its file is not known)."""
        found = self._files.get(span.get("source")) if span else None
        if found is None or "start" not in span or "end" not in span:
            return None
        return found[1].encode()[span["start"]:span["end"]].decode(errors="replace")


def _call_argument_names(text: str, function: str) -> list | None:
    """The names of the arguments of the call `function(...)` that `text` is, in order (None
    for a positional one), or None if text is not such a call."""
    tokens = tokenize(text)
    if len(tokens) < 3 or tokens[0].text != function or tokens[1].text != "(" or \
            tokens[-1].text != ")":
        return None
    names, depth, start = [], 1, True
    for k, token in enumerate(tokens[2:-1], start=2):
        if depth == 1 and start:
            named = token.kind == "ident" and tokens[k + 1].text == "="
            names.append(token.text if named else None)
        start = False
        if token.text in "([{":
            depth += 1
        elif token.text in ")]}":
            depth -= 1
        elif token.text == "," and depth == 1:
            start = True
        if depth == 0:
            return None   # the call ends before the last token: not one call
    return names if depth == 1 and (names == [] or not start) else None


def _bound_arguments(names: list | None, parameters: tuple) -> dict | None:
    """{parameter: index of its argument} of a call whose arguments have `names` (None for a
    positional one) to a function of `parameters`, each given exactly once; None if the
    arguments do not bind so (MLS 12.4.1: the positional ones first, then the named)."""
    if names is None or len(names) != len(parameters):
        return None
    slots = {}
    for k, name in enumerate(names):
        if name is None:
            if len(slots) != k:
                return None   # a positional argument after a named one
            name = parameters[k]
        if name not in parameters or name in slots:
            return None
        slots[name] = k
    return slots


def first_span(node):
    """The first source span found in a rumoca expression tree (depth first)."""
    if isinstance(node, dict):
        if "span" in node and isinstance(node["span"], dict) and "source" in node["span"]:
            return node["span"]
        for v in node.values():
            s = first_span(v)
            if s:
                return s
    elif isinstance(node, list):
        for v in node:
            s = first_span(v)
            if s:
                return s
    return None


def tag(node):
    """(kind, body) of a rumoca tagged-union node such as {"Binary": {...}}."""
    if isinstance(node, str):
        return node, {}
    (kind, body), = node.items()
    return kind, body


@dataclass
class Context:
    no_event: bool = False
    function: ir.Function | None = None     # translating a function body
    argument: bool = False                  # (in a function body) an argument: arrays allowed
    where: ir.Location | None = None
    static: bool = False                    # inside der()/pre(): subscripts known at translation
    binders: dict | None = None             # for-equation indices -> values, expanding a loop
    algorithm: AlgorithmSection | None = None     # translating a model's algorithm section
    top: AlgorithmSection | None = None           # ... at its top level (not inside a statement)

    def but(self, **changes):
        values = dict(self.__dict__)
        values.update(changes)
        return Context(**values)


@dataclass
class AlgorithmSection:
    """An algorithm section being translated into a function of the model variables it
    reads: outputs maps the variables it assigns to their locals, reads the expressions it
    reads (model context) to theirs."""
    function: ir.Function
    outputs: dict
    reads: dict



_STRING = ir.STRING   # a String constant: evaluated, or an external function's argument


def _assigned_before_read(statements: list, local: str) -> bool:
    """Whether the statements certainly assign the function local `local` (a whole-variable
    assignment at their top level, not inside an if, when or loop) before anything mentions
    it; a statement that mentions it before that, even in a branch, makes the answer False."""
    for st in statements:
        if st.kind == "assign" and st.target == ir.Local(local):
            return not _mentions(st.value, local)
        if st.kind == "call" and ir.Local(local) in st.target:
            return not _mentions(st.value, local) and not _mentions(st.target, local, skip=True)
        if _mentions(st, local):
            return False
    return False


def _mentions(node, local: str, skip: bool = False) -> bool:
    """Whether node (an expression, a Statement, or lists and tuples of them) mentions the
    local `local` anywhere; with skip, a bare Local(local) at the top of a tuple is not
    counted (the targets of a call statement)."""
    if isinstance(node, (list, tuple)):
        return any(not (skip and item == ir.Local(local)) and _mentions(item, local)
                   for item in node)
    if isinstance(node, ir.Statement):
        return any(_mentions(part, local) for part in (node.target, node.value, node.body,
                                                        node.branches, node.otherwise))
    if dataclasses.is_dataclass(node):
        return any(isinstance(n, (ir.Local, ir.LocalElement)) and n.name == local
                   or isinstance(n, ir.ArrayArg) and n.base == local for n in ir.walk(node))
    return False


def _zero(type_: str):
    """The zero of a type: false, 0 or 0.0."""
    return ir.Const(False, ir.BOOLEAN) if type_ == ir.BOOLEAN else ir.Const(
        0, ir.INTEGER) if type_ == ir.INTEGER else ir.Const(0.0)


def _is_string(e) -> bool:
    return isinstance(e, ir.Const) and e.type == _STRING


def _both(a, b):
    """a and b, either of which may be None (true)."""
    if a is None:
        return b
    return a if b is None else ir.Op("and", (a, b))


def _subscript_text(subs) -> str:
    return "[" + ", ".join(":" if s is None else str(list(s)) if isinstance(s, tuple) else str(s)
                           for s in subs) + "]"


def _number(e):
    """The float value of an expression without variables, else None."""
    e = fold(e) if e is not None else None
    return float(e.value) if isinstance(e, ir.Const) else None


def _equation_text(residual) -> str:
    if isinstance(residual, ir.Op) and residual.op == "-":
        return f"{ir.format_expr(residual.args[0])} = {ir.format_expr(residual.args[1])}"
    return f"0 = {ir.format_expr(residual)}"


def fold(e):
    """Evaluates an expression without variables to a Const; returns other expressions unchanged."""
    if e is None or isinstance(e, ir.Const):
        return e
    try:
        value = ir.evaluate(e, {})
    except (KeyError, TypeError, ValueError, ZeroDivisionError, OverflowError):
        return e
    if isinstance(value, bool):
        return ir.Const(value, ir.BOOLEAN)
    if isinstance(value, int):
        return ir.Const(value, ir.INTEGER)
    return ir.Const(float(value), ir.REAL)

