"""Symbolic differentiation of IR expressions, for index reduction.

`derivative(e, leaf, functions)` differentiates e by the chain rule; `leaf(name)` gives the
derivative of the variable `name` (a Ref, or a Der as its derivative's name), so the same code
gives time derivatives (leaf: x -> der(x), parameters -> 0) and partial derivatives (leaf: 1
for one variable, 0 for the others).  Modelica functions are differentiated through their
`derivative` annotation, or, without one, by inlining a body of assignments and if-statements.
Raises NotDifferentiable, saying why, for what it cannot differentiate.
"""
from __future__ import annotations

import dataclasses
import math

from .. import ir
from .solve import ONE, ZERO, add, div, mul, neg, sub
from .structure import derivative_name

TWO = ir.Const(2.0)


class NotDifferentiable(Exception):
    """An expression without a derivative the exporter can form (the message says why)."""


def is_zero(e) -> bool:
    return isinstance(e, ir.Const) and e.type != ir.BOOLEAN and e.value == 0


def derivative(e, leaf, functions: dict, generated: dict = None):
    """d e: the derivative of expression e, where leaf(name) -> derivative of that variable.
    With `generated` (a dict, filled in): a function without a derivative annotation that
    cannot be inlined (loops, array inputs) is differentiated into a forward-mode function of
    its own (forward_function), added to `generated` and to `functions`, and a call none of
    whose arguments changes has the derivative zero, and a delay() has the derivative of the
    runtime's interpolation of its history (directional derivatives; index reduction keeps to
    annotations and inlining, and refuses a delay).  Raises NotDifferentiable."""
    return _Differentiator(leaf, functions, generated).d(e)


def partial(e, name: str, functions: dict):
    """The partial derivative of e with respect to the variable `name` (a derivative 'der(x)'
    counts as a variable of its own)."""
    return derivative(e, lambda n: ONE if n == name else ZERO, functions)


class _Differentiator:
    def __init__(self, leaf, functions, generated=None, local_leaf=None):
        self.leaf = leaf
        self.functions = functions
        self.generated = generated
        self.local_leaf = local_leaf   # in a function body: Local / LocalElement -> derivative

    def d(self, e):
        if isinstance(e, ir.Const):
            return ZERO
        if self.local_leaf is not None and isinstance(e, (ir.Local, ir.LocalElement)):
            return self.local_leaf(e)
        if self.local_leaf is not None and isinstance(e, ir.Size):
            return ZERO
        if isinstance(e, ir.Ref):
            return self.leaf(e.name)
        if isinstance(e, ir.Der):
            return self.leaf(derivative_name(e.name))
        if isinstance(e, ir.Pre):
            return ZERO              # constant between events
        if isinstance(e, ir.Element):
            # A run-time subscript into an array: differentiable if no element changes.
            return self._constant_elements(e, f"{e.base}[...] with a subscript known only at "
                                              "run time")
        if isinstance(e, ir.Op):
            return self.op(e)
        if isinstance(e, ir.If):
            values = [self.d(v) for _, v in e.branches]
            otherwise = self.d(e.otherwise)
            if all(is_zero(v) for v in values) and is_zero(otherwise):
                return ZERO
            return ir.If(tuple((c, v) for (c, _), v in zip(e.branches, values)), otherwise)
        if isinstance(e, ir.Call):
            return self.call(e)
        if isinstance(e, ir.FunctionCall):
            return self.function_call(e)
        if isinstance(e, ir.Relation):
            raise NotDifferentiable(f"the Boolean expression {ir.format_expr(e)} has no derivative")
        if isinstance(e, ir.Delay) and self.generated is not None:
            return self.delay(e)
        raise NotDifferentiable(f"{ir.format_expr(e)} cannot be differentiated")

    def delay(self, e):
        # Directional derivatives only: the history's recorded points are constants of the point
        # the derivative is taken at, and the current evaluation's value and the time move.  Index
        # reduction, which would need the derivative along the trajectory, refuses a delay.
        d_value, d_delay_time, d_time = self.d(e.value), self.d(e.delay_time), self.leaf("time")
        if is_zero(d_value) and is_zero(d_delay_time) and is_zero(d_time):
            return ZERO
        return ir.DelayDerivative(e.value, e.delay_time, e.delay_max, e.index, d_value,
                                  d_delay_time, d_time)

    def _constant_elements(self, e, what):
        # The leaf of any element stands for all: elements of one array share a variability.
        shape = e.shape
        names = [f"{e.base}[{','.join(map(str, index))}]" for index in _indices(shape)]
        if all(is_zero(self.leaf(n)) for n in names):
            return ZERO
        raise NotDifferentiable(f"{what} is differentiated")

    def op(self, e):
        a = e.args
        if e.op == "neg":
            return neg(self.d(a[0]))
        if e.op in ("and", "or", "not"):
            raise NotDifferentiable(f"the Boolean expression {ir.format_expr(e)} has no derivative")
        da, db = self.d(a[0]), self.d(a[1])
        if e.op == "+":
            return add(da, db)
        if e.op == "-":
            return sub(da, db)
        if e.op == "*":
            return add(mul(da, a[1]), mul(a[0], db))
        if e.op == "/":
            return sub(div(da, a[1]), div(mul(a[0], db), ir.Op("^", (a[1], TWO))))
        if e.op == "^":
            base, exponent = a
            result = ZERO
            if not is_zero(da):       # n a^(n-1) a'
                lowered = (ir.Const(exponent.value - 1, exponent.type)
                           if isinstance(exponent, ir.Const) else sub(exponent, ONE))
                power = base if _is_one(lowered) else ir.Op("^", (base, lowered))
                result = mul(mul(exponent, power), da)
            if not is_zero(db):       # a^b log(a) b'
                result = add(result, mul(mul(e, ir.Call("log", (base,))), db))
            return result
        raise NotDifferentiable(f"operator {e.op} cannot be differentiated")

    def call(self, e):
        name, args = e.name, e.args
        if name in ("sign", "floor", "ceil", "integer", "div"):
            return ZERO              # piecewise constant
        if name in ("min", "max"):
            pick = ir.Relation("<" if name == "min" else ">", args[0], args[1])
            first, second = self.d(args[0]), self.d(args[1])
            if is_zero(first) and is_zero(second):
                return ZERO
            return ir.If(((pick, first),), second)
        if name in ("mod", "rem"):   # a - floor(a/b) b, a - div(a, b) b
            step = ir.Call("floor", (ir.Op("/", args),)) if name == "mod" else ir.Call("div", args)
            return sub(self.d(args[0]), mul(step, self.d(args[1])))
        if name == "atan2":          # d atan(y/x) = (x dy - y dx) / (x^2 + y^2)
            y, x = args
            dy, dx = self.d(y), self.d(x)
            if is_zero(dy) and is_zero(dx):
                return ZERO
            return div(sub(mul(x, dy), mul(y, dx)),
                       add(ir.Op("^", (x, TWO)), ir.Op("^", (y, TWO))))
        (a,) = args
        da = self.d(a)
        if is_zero(da):
            return ZERO
        outer = {
            "abs": lambda: ir.Call("sign", (a,)),
            "sqrt": lambda: div(ONE, mul(TWO, e)),
            "sin": lambda: ir.Call("cos", (a,)),
            "cos": lambda: neg(ir.Call("sin", (a,))),
            "tan": lambda: div(ONE, ir.Op("^", (ir.Call("cos", (a,)), TWO))),
            "asin": lambda: div(ONE, ir.Call("sqrt", (sub(ONE, ir.Op("^", (a, TWO))),))),
            "acos": lambda: neg(div(ONE, ir.Call("sqrt", (sub(ONE, ir.Op("^", (a, TWO))),)))),
            "atan": lambda: div(ONE, add(ONE, ir.Op("^", (a, TWO)))),
            "sinh": lambda: ir.Call("cosh", (a,)),
            "cosh": lambda: ir.Call("sinh", (a,)),
            "tanh": lambda: sub(ONE, ir.Op("^", (e, TWO))),
            "exp": lambda: e,
            "log": lambda: div(ONE, a),
            "log10": lambda: div(ONE, mul(a, ir.Const(math.log(10.0)))),
        }.get(name)
        if outer is None:
            raise NotDifferentiable(f"the built-in function {name}() cannot be differentiated")
        return mul(outer(), da)

    def function_call(self, e):
        fn = self.functions[e.name]
        if fn.derivative is not None:
            annotated = self.annotated(e, fn)
            if annotated is not None:
                return annotated
        if self.generated is not None:
            changes = [self.argument_derivative(a, formal) for a, formal in zip(e.args, fn.inputs)]
            if all(_all_zero(c) for c in changes):
                return ZERO
        if fn.external is not None:   # its body is C: only an annotation differentiates it
            why = ("its derivative annotation does not apply (an input it declares "
                   "zeroDerivative changes)" if fn.derivative is not None else
                   "it has no derivative annotation (annotation(derivative = ...))")
            raise NotDifferentiable(f"the external function {e.name} cannot be differentiated: "
                                    f"{why}")
        body = inline(fn, e.args, e.output)
        if body is None and self.generated is not None:
            return self.forward_call(e, fn, changes)
        if body is None:
            why = ("its derivative annotation does not apply (an input it declares "
                   "zeroDerivative changes)" if fn.derivative is not None else
                   "it has no derivative annotation (annotation(derivative = ...)) and its "
                   "body is not a sequence of assignments and if-statements the exporter can "
                   "inline")
            raise NotDifferentiable(f"the function {e.name} cannot be differentiated: {why}")
        return self.d(body)

    def argument_derivative(self, arg, formal):
        """The derivative of an argument: a scalar's, or an array's (an array that is a local of
        the function being differentiated: zero where its elements do not change)."""
        if formal.type != ir.REAL:
            return ZERO
        if not formal.ndims:
            return self.d(arg)
        if isinstance(arg, ir.ArrayArg):
            return self.array_derivative(arg)
        if self.local_leaf is not None and isinstance(arg, ir.Local):
            return self.local_leaf(arg)
        raise NotDifferentiable(f"the array argument {ir.format_expr(arg)} cannot be "
                                "differentiated")

    def forward_call(self, e, fn, changes):
        """The derivative of a call of fn by its forward-mode function (forward_function):
        the call with the derivatives of its scalar Real arguments appended.  Its array
        arguments must not change."""
        for formal, change in zip(fn.inputs, changes):
            if formal.ndims and not _all_zero(change):
                raise NotDifferentiable(f"the function {e.name} cannot be differentiated: its "
                                        f"array input {formal.name} changes")
        output = fn.outputs[e.output]
        if output.type != ir.REAL or output.ndims or e.index is not None:
            raise NotDifferentiable(f"the function {e.name} cannot be differentiated: its "
                                    f"output {output.name} is not a Real scalar")
        name = f"{fn.name}.forward{e.output + 1}"
        if name not in self.functions:
            forward = forward_function(fn, e.output, name, self.functions, self.generated)
            self.functions[name] = forward
            self.generated[name] = forward
        extra = tuple(c for formal, c in zip(fn.inputs, changes)
                      if formal.type == ir.REAL and not formal.ndims)
        return ir.FunctionCall(name, e.args + extra, 0, None)

    def annotated(self, e, fn):
        """der(f(x)) = f_der(x, der(x)) by the function's derivative annotation (Modelica 12.7.1:
        the inputs, then the derivatives of the Real inputs that are neither zeroDerivative nor
        noDerivative; the derivative of f's k-th output is f_der's k-th); None when a
        zeroDerivative input changes."""
        name, kinds = fn.derivative
        extra = []
        for arg, formal, kind in zip(e.args, fn.inputs, kinds):
            if formal.type != ir.REAL:
                continue
            change = self.array_derivative(arg) if formal.ndims else self.d(arg)
            if kind == "ZeroDerivative" and not _all_zero(change):
                return None
            if kind == "Differentiate":
                extra.append(change)
        if name not in self.functions:
            raise NotDifferentiable(f"the derivative function {name} of {e.name} is not known")
        return dataclasses.replace(e, name=name, args=e.args + tuple(extra))

    def array_derivative(self, arg):
        """The derivative of an array argument, as an array literal."""
        if arg.base is None:
            return ir.ArrayArg(None, arg.shape, None, tuple(self.d(x) for x in arg.elements))
        names = [f"{arg.base}[{','.join(map(str, index))}]" for index in _indices(arg.shape)]
        if arg.row is not None or len(arg.shape) > 1:
            if all(is_zero(self.leaf(n)) for n in names):
                return ir.ArrayArg(None, arg.shape, None, (ZERO,) * len(names))
            raise NotDifferentiable(f"the array argument {ir.format_expr(arg)} changes")
        return ir.ArrayArg(None, arg.shape, None, tuple(self.leaf(n) for n in names))


def _all_zero(change) -> bool:
    if isinstance(change, ir.ArrayArg):
        return all(is_zero(x) for x in change.elements)
    return is_zero(change)


def _is_one(e) -> bool:
    return isinstance(e, ir.Const) and e.type != ir.BOOLEAN and e.value == 1


def _indices(shape):
    if not shape:
        return [()]
    return [(k,) + rest for k in range(1, shape[0] + 1) for rest in _indices(shape[1:])]


# ---- forward-mode functions -----------------------------------------------------------------

def forward_function(fn: ir.Function, output: int, name: str, functions: dict,
                     generated: dict) -> ir.Function:
    """The function `name` that returns the derivative of fn's output number `output` (a Real
    scalar) from fn's inputs and, appended, the derivatives of its scalar Real inputs: fn's
    body with, before each assignment of a scalar Real, the assignment of its derivative
    (d#v := d(value), by the chain rule on the values before it), in the same loops and
    branches.  Array inputs are taken as constant (the caller checks that they are); a body
    that assigns Real array elements or calls a function of several outputs is refused
    (NotDifferentiable)."""
    def d_name(n):
        return "d#" + n
    scalars = {a.name for a in fn.inputs + fn.outputs + fn.locals
               if a.type == ir.REAL and not a.ndims}
    real_arrays = {a.name for a in fn.outputs + fn.locals if a.ndims and a.type == ir.REAL}

    def local_leaf(e):
        if isinstance(e, ir.Local):
            if e.name in scalars:
                return ir.Local(d_name(e.name))
            if e.name in real_arrays:
                raise NotDifferentiable(f"the function {fn.name} cannot be differentiated: it "
                                        f"computes the Real array {e.name}")
            return ZERO
        if e.name in real_arrays:
            raise NotDifferentiable(f"the function {fn.name} cannot be differentiated: it "
                                    f"computes the Real array {e.name}")
        return ZERO          # an element of an input array: constant
    differentiator = _Differentiator(lambda n: ZERO, functions, generated, local_leaf)

    def transform(statements):
        out = []
        for st in statements:
            if st.kind == "assign":
                target = st.target
                if isinstance(target, ir.Local) and target.name in scalars:
                    out.append(ir.Statement("assign", ir.Local(d_name(target.name)),
                                            differentiator.d(st.value)))
                elif isinstance(target, ir.LocalElement) and target.name in real_arrays:
                    raise NotDifferentiable(f"the function {fn.name} cannot be differentiated: "
                                            f"it assigns elements of the Real array {target.name}")
                out.append(st)
            elif st.kind in ("for", "while"):
                out.append(dataclasses.replace(st, body=transform(st.body)))
            elif st.kind == "assert":   # checked in the derivative's function too
                out.append(st)
            elif st.kind == "if":
                out.append(dataclasses.replace(
                    st, branches=[(c, transform(b)) for c, b in st.branches],
                    otherwise=transform(st.otherwise)))
            elif st.kind == "call" and not any(
                    t is not None and getattr(t, "name", None) in scalars | real_arrays
                    for t in st.target):
                out.append(st)   # only non-Real outputs are used
            else:
                raise NotDifferentiable(f"the function {fn.name} cannot be differentiated: "
                                        f"its body has a '{st.kind}' statement that assigns Reals")
        return out
    body = transform(fn.body)
    result = fn.outputs[output]
    d_inputs = [ir.FunctionArg(d_name(a.name), ir.REAL, 0) for a in fn.inputs
                if a.type == ir.REAL and not a.ndims]
    d_locals = [ir.FunctionArg(d_name(a.name), ir.REAL, 0) for a in fn.outputs + fn.locals
                if a.type == ir.REAL and not a.ndims and a is not result]
    # fn's outputs and the derivatives of its locals are outputs too, after the one returned
    # (callers pass NULL for them): a variable computed and not read would be one the C
    # compiler warns about
    return dataclasses.replace(
        fn, name=name, inputs=list(fn.inputs) + d_inputs,
        outputs=[ir.FunctionArg(d_name(result.name), ir.REAL, 0)] + list(fn.outputs) + d_locals,
        locals=list(fn.locals), body=body, derivative=None)


# ---- inlining -------------------------------------------------------------------------------

def inline(fn: ir.Function, args: tuple, output: int = 0):
    """Output number `output` (0-based) of `fn` as an expression of the arguments, for a body
    of scalar assignments and if-statements (no loops, calls of several outputs or early
    returns; array inputs only as elements with constant subscripts, such as
    Blocks.Interfaces.Adaptors.Functions.state1der1's `u[2]`); None for any other body."""
    if any(a.ndims for a in fn.outputs + fn.locals):
        return None
    values = {}
    for formal, arg in zip(fn.inputs, args):
        if formal.ndims and not (isinstance(arg, ir.ArrayArg) and arg.row is None
                                 and all(isinstance(n, int) for n in arg.shape)
                                 and len(arg.shape) == formal.ndims):
            return None
        values[formal.name] = arg
    values = _run(fn.body, values)
    if values is None or fn.outputs[output].name not in values:
        return None
    return values[fn.outputs[output].name]


def _run(statements, values):
    """values (name -> expression) after the statements, or None if one cannot be inlined."""
    values = dict(values)
    for st in statements:
        if st.kind == "assign" and isinstance(st.target, ir.Local):
            value = _substitute(st.value, values)
            if value is None:
                return None
            values[st.target.name] = value
        elif st.kind == "if":
            conditions, outcomes = [], []
            for condition, body in st.branches:
                condition = _substitute(condition, values)
                outcome = _run(body, values)
                if condition is None or outcome is None:
                    return None
                conditions.append(condition)
                outcomes.append(outcome)
            otherwise = _run(st.otherwise, values)
            if otherwise is None:
                return None
            for name in {n for o in outcomes + [otherwise] for n in o}:
                if any(name not in o for o in outcomes + [otherwise]):
                    return None      # assigned on one path only
                values[name] = ir.If(tuple(zip(conditions, (o[name] for o in outcomes))),
                                     otherwise[name])
        else:
            return None
    return values


def _element(array, subscripts):
    """The element of an array argument (an ir.ArrayArg: a literal or a whole variable) at
    constant 1-based subscripts; None for anything else, or a subscript outside the array."""
    if not isinstance(array, ir.ArrayArg) or len(subscripts) != len(array.shape):
        return None
    index = []
    for s, n in zip(subscripts, array.shape):
        if not (isinstance(s, ir.Const) and s.type != ir.BOOLEAN and float(s.value).is_integer()
                and 1 <= s.value <= n):
            return None
        index.append(int(s.value))
    if array.base is not None:
        return ir.Ref(f"{array.base}[{','.join(map(str, index))}]")
    flat = 0
    for k, n in zip(index, array.shape):
        flat = flat * n + (k - 1)
    return array.elements[flat] if flat < len(array.elements) else None


def _substitute(e, values):
    """e with each Local replaced by its value; None if e uses what inlining cannot express."""
    if isinstance(e, ir.Local):
        value = values.get(e.name)
        return None if isinstance(value, ir.ArrayArg) else value   # a whole array: not inlined
    if isinstance(e, ir.LocalElement):
        return _element(values.get(e.name), [_substitute(s, values) for s in e.subscripts])
    if isinstance(e, (ir.Size, ir.ArrayArg)):
        return None
    if isinstance(e, ir.Op):
        args = tuple(_substitute(a, values) for a in e.args)
        return None if None in args else ir.Op(e.op, args)
    if isinstance(e, ir.Relation):
        lhs, rhs = _substitute(e.lhs, values), _substitute(e.rhs, values)
        return None if lhs is None or rhs is None else ir.Relation(e.op, lhs, rhs, e.event)
    if isinstance(e, (ir.Call, ir.FunctionCall)):
        args = tuple(_substitute(a, values) for a in e.args)
        return None if None in args else dataclasses.replace(e, args=args)
    if isinstance(e, ir.If):
        parts = [(_substitute(c, values), _substitute(v, values)) for c, v in e.branches]
        otherwise = _substitute(e.otherwise, values)
        if otherwise is None or any(c is None or v is None for c, v in parts):
            return None
        return ir.If(tuple(parts), otherwise)
    return e
