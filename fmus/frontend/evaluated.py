"""Parameters with the annotation Evaluate = true (MLS 18.3): their values are used when the
model is translated, so that what they switch off leaves the model's structure.

`Capacitor C1(final C = CapVal)` with `parameter SI.Capacitance CapVal = 0 annotation(Evaluate =
true)` (the MSL's HeatingNPN_NORGate) has the equation `i = C * der(v)`; with C's value used it
is `i = 0`, and v is no state: the capacitor is an open circuit, as the model's author meant.
Left tunable, C = 0 makes the derivatives of the capacitors' voltages undetermined, and the
model cannot be initialised.

Which parameters: those rumoca marks as evaluated (its flag `evaluate`, not `evaluate_refused`)
whose declaration has the annotation, or which a modification binds to an expression of such
parameters (`C1(final C = CapVal)`); rumoca also marks parameters declared or modified `final`
(`final parameter Real rpm = 2*pi/60`, `signalSource(final offset = offset)`), which stay
parameters.  Not one computed by the initialisation (fixed = false), nor one whose value cannot
be known when the model is translated.  Each is exported as a constant (the translation used
its value: an importer cannot change it) and substituted into the equations that refer to it,
which are then simplified: constant subexpressions folded, products with an exact zero dropped;
so is a Real variable such an equation leaves equal to a constant, in the other equations.
Equations that refer to none of them are left as they are, to the bit."""
from __future__ import annotations

import bisect

from .. import ir
from ..errors import ModelError
from .nodes import Context, fold
from .source_index import _closing, _statement_end, tokenize


class EvaluatedParameters:
    """The Translator's part that finds the evaluated parameters and substitutes them."""

    def evaluated_parameters(self) -> dict:
        """{scalar name: ir.Const} of the parameters evaluated by MLS 18.3, each marked
        structural (exported as a constant)."""
        values: dict = {}
        flagged = {name: var for name, var in self.flat["variables"].items()
                   if var.get("evaluate") and not var.get("evaluate_refused")
                   and self._is_tunable_parameter(name)}
        evaluated = {name for name, var in flagged.items() if self._declares_evaluate(var)}
        changed = True
        while changed:     # a modification may bind a parameter to an evaluated one
            changed = False
            for name, var in flagged.items():
                if name not in evaluated and self._bound_to_evaluated(name, var, evaluated):
                    evaluated.add(name)
                    changed = True
        for name in flagged:   # in declaration order: a binding reads the ones before it
            if name in evaluated:
                known = self._value_when_translated(self._elements(name))
                if known is not None:
                    values.update(known)
        return values

    def _elements(self, name: str) -> list:
        return self.arrays[name][1] if name in self.arrays else [name]

    def _is_tunable_parameter(self, name: str) -> bool:
        elements = self._elements(name)
        var = self.variables.get(elements[0]) if elements else None
        return var is not None and var.variability == "parameter" and var.fixed is not False

    def _declares_evaluate(self, var: dict) -> bool:
        """Whether the declaration of this (rumoca) variable has the annotation Evaluate = true
        (rumoca's flag also marks parameters declared or modified `final`): the tokens of its
        file from the end of its name to the end of its component declaration (`;`, or `,` in a
        list), outside brackets, hold `annotation(... Evaluate = true ...)`."""
        span = var.get("source_span")
        text = self.sources.file_text(span)
        if text is None or "end" not in span:
            return False
        tokens = tokenize(text)    # the file's, tokenized once (source_index keeps them)
        offset = span["end"] if text.isascii() else len(
            text.encode()[:span["end"]].decode(errors="replace"))
        k = bisect.bisect_left(tokens, offset, key=lambda token: token.start)
        end = _statement_end(tokens, k, (";", ","))
        depth = 0
        for j in range(k, end):
            depth += tokens[j].text in "([{"
            depth -= tokens[j].text in ")]}"
            if depth == 0 and tokens[j].text == "annotation" and j + 1 < end \
                    and tokens[j + 1].text == "(":
                words = [t.text for t in tokens[j + 2:_closing(tokens, j + 1)]]
                return any(words[i:i + 3] == ["Evaluate", "=", "true"]
                           for i in range(len(words)))
        return False

    def _bound_to_evaluated(self, name: str, var: dict, evaluated: set) -> bool:
        """Whether a modification binds the parameter to an expression that names evaluated
        parameters and nothing else that varies (`C1(final C = CapVal)`).  rumoca gives such a
        binding as the value it evaluated, so its names are read from the source text and
        looked up from the scope of the component outward."""
        if not var.get("binding_from_modification"):
            return False
        binding = var.get("binding") or {}
        spans = [value.get("span") for value in binding.values() if isinstance(value, dict)]
        text = self.sources.text(spans[0]) if spans and spans[0] else None
        if text is None:
            return False
        names = [t.text for t in tokenize(text) if t.kind == "ident"]
        if not names:
            return False
        scopes = name.split(".")[:-1]
        for word in names:
            candidates = (".".join(scopes[:k] + [word]) for k in range(len(scopes), -1, -1))
            found = next((c for c in candidates if c in self.flat["variables"]), None)
            if found not in evaluated:
                return False
        return True

    def _value_when_translated(self, names: list):
        """{name: ir.Const} of these elements of one parameter, each marked structural; None
        (nothing marked) where any of them cannot be known when the model is translated."""
        before = set(self.structural), dict(self._known)
        try:
            result = {}
            for name in names:
                var = self.variables[name]
                value = self.known_variable(name, Context(where=var.location), None,
                                            f"the value of {name} (Evaluate = true)")
                result[name] = ir.Const(bool(value) if var.type == ir.BOOLEAN else value, var.type)
            return result
        except ModelError:
            self.structural, self._known = before
            return None

    def with_evaluated(self, equations: list, initial: list, values: dict) -> tuple:
        """(equations, initial equations) with the evaluated parameters' values in place of
        them, simplified where one was substituted; then, as long as that leaves an equation
        `v = constant` of a Real variable that is no state, the constant in place of v in the
        other equations (`Capcjc = Cjc * powlin(...)` with Cjc = 0 makes Capcjc 0, and so
        `cbc = Taur * ... + Capcjc` makes cbc, whose `cbc * der(vbc)` then goes; v keeps its
        own equation and stays a variable of the FMU)."""
        if not values:
            return equations, initial
        known = dict(values)
        lists = [list(equations), list(initial)]
        derivatives = {n.name for eqs in lists for eq in eqs for n in ir.walk(eq.residual)
                       if isinstance(n, ir.Der)}
        own = {}     # variable -> the equation that makes it constant (not rewritten)
        changed = True
        while changed:
            changed = False
            for eqs in lists:
                for k, eq in enumerate(eqs):
                    if own.get(_constant_of(eq.residual)) is eq or not any(
                            isinstance(n, ir.Ref) and n.name in known
                            for n in ir.walk(eq.residual)):
                        continue
                    eq = eqs[k] = ir.Equation(simplified(substituted(eq.residual, known)),
                                              eq.location, eq.text)
                    changed = True
                    name = _constant_of(eq.residual)
                    var = self.variables.get(name)
                    if (var is not None and name not in known and name not in derivatives
                            and var.type == ir.REAL and var.variability == "continuous"):
                        known[name], own[name] = _constant_value(eq.residual), eq
        return lists[0], lists[1]


def _constant_of(residual):
    """The name of v where the residual says v = constant (v, v - c, c - v, -v), else None."""
    if isinstance(residual, ir.Op) and residual.op == "neg":
        residual = residual.args[0]
    if isinstance(residual, ir.Ref):
        return residual.name
    if isinstance(residual, ir.Op) and residual.op == "-":
        a, b = residual.args
        if isinstance(a, ir.Ref) and isinstance(b, ir.Const):
            return a.name
        if isinstance(b, ir.Ref) and isinstance(a, ir.Const):
            return b.name
    return None


def _constant_value(residual) -> ir.Const:
    """The constant c of a residual _constant_of recognises."""
    if isinstance(residual, ir.Op) and residual.op == "-":
        return next(a for a in residual.args if isinstance(a, ir.Const))
    return ir.Const(0.0, ir.REAL)


def substituted(e, values: dict):
    """e with each Ref of `values` replaced by its Const."""
    return ir.rewrite(e, lambda n: values.get(n.name) if isinstance(n, ir.Ref) else None)


def simplified(e):
    """e with constant subexpressions folded, x * 0, 0 * x and 0 / x as 0 (of the other
    operand's type), x + 0, x - 0 as x and 0 - x as -x.  An if-expression keeps its branches
    (its condition is decided when the FMU runs, as before): dropping a branch with a der()
    in it changes which variables are states, and the MSL's signal adaptors (their unused
    `if use_fder then -der(y) else 0`) then pair an equation with a variable it only seems to
    depend on (a function's noDerivative input)."""
    return ir.rewrite(e, _simplified_node)


def _simplified_node(e):
    """The simplified form of e, whose children are simplified (None: e itself)."""
    if isinstance(e, ir.Op) and e.op in ("*", "/", "+", "-"):
        a, b = e.args
        zero_a, zero_b = _is_zero(a), _is_zero(b)
        if (e.op == "*" and (zero_a or zero_b)) or (e.op == "/" and zero_a):
            real = ir.REAL in (_type(a), _type(b)) or e.op == "/"
            return ir.Const(0.0 if real else 0, ir.REAL if real else ir.INTEGER)
        if e.op in ("+", "-") and zero_b:
            return a
        if e.op == "+" and zero_a:
            return b
        if e.op == "-" and zero_a:
            return ir.Op("neg", (b,))
    # folded where its children are constants (they are simplified already): an expression
    # with a variable inside, an if-expression's untaken branch among them, is not
    children = ir.children(e)
    return fold(e) if children and all(isinstance(c, ir.Const) for c in children) else None


def _is_zero(e) -> bool:
    return isinstance(e, ir.Const) and e.type in (ir.REAL, ir.INTEGER) and e.value == 0


def _type(e):
    """The type of e where it is a constant; REAL otherwise (what a product with it has at
    most)."""
    return e.type if isinstance(e, ir.Const) else ir.REAL
