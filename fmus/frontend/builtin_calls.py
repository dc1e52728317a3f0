"""The translator's built-in operators: the mathematical functions, the array functions (expanded
by `arrays`), `homotopy` (its actual argument, MLS 3.7.4) and the operators of events and time
(`initial`, `edge`, `sample`, `delay`, ...)."""
from __future__ import annotations

import rumoca

from .. import ir
from . import arrays
from .nodes import (
    _ARRAY_BUILTINS,
    _CLOCKED,
    _EVENT_BUILTINS,
    _MATH,
    _bound_arguments,
    _call_argument_names,
    fold,
)


class BuiltinCalls:
    """Methods of the translator (`translator.Translator`); they use its state and each other."""

    def expr_BuiltinCall(self, body, ctx, node):
        fname, args = body["function"], body["args"]
        if fname in _EVENT_BUILTINS:
            return self.event_builtin(fname, args, ctx, node)
        if fname in ("Der", "Pre") and ctx.algorithm is not None:
            model_value = self.expr_BuiltinCall(body, ctx.but(function=None, algorithm=None), node)
            return self.algorithm_read(model_value, ctx, node)
        if fname in ("Der", "Pre"):
            target = self.value(args[0], ctx.but(static=True))
            wrap = ir.Der if fname == "Der" else ir.Pre

            def apply(t):
                if not isinstance(t, ir.Ref) or t.name == "time":
                    self.unsupported(f"{fname.lower()}() of an expression (only of a variable)",
                                     ctx, node)
                return wrap(t.name)
            return arrays.elementwise(apply, target)
        if fname == "NoEvent":
            return self.value(args[0], ctx.but(no_event=True))
        if fname == "Homotopy":
            actual = self.homotopy_actual(body, ctx, node)
            value = self.value(args[actual], ctx)
            if ctx.function is not None:
                return value
            simplified = self.value(args[1 - actual], ctx)
            if simplified == value or isinstance(value, arrays.Array) \
                    or isinstance(simplified, arrays.Array):
                return value
            # the initialization is solved with `simplified` first, then with `actual` from
            # that solution (MLS 3.7.4.4: a homotopy from the simplified to the actual model, in
            # one step); in simulation it is `actual`
            return ir.If(((ir.Phase("homotopy"), simplified),), value)
        if fname == "Smooth":
            return self.value(args[1], ctx.but(no_event=True))
        if fname == "Size":
            if ctx.function is not None:
                name = self.expr(args[0], ctx.but(argument=True))
                dim = fold(self.expr(args[1], ctx)) if len(args) > 1 else ir.Const(1)
                return ir.Size(name.name if isinstance(name, ir.Local) else name.base, int(dim.value))
            array = self.value(args[0], ctx)
            shape = array.shape if isinstance(array, arrays.Array) else ()
            if len(args) == 1:
                return arrays.Array((len(shape),), tuple(ir.Const(n, ir.INTEGER) for n in shape))
            dim = int(self.known(self.expr(args[1], ctx), ctx, node, "the dimension of size()"))
            if not 1 <= dim <= len(shape):
                self.fail(f"size(..., {dim}) of an array {arrays.shape_text(shape)}", ctx, node)
            return ir.Const(shape[dim - 1], ir.INTEGER)
        if ctx.function is None and fname in _ARRAY_BUILTINS:
            return self.array_builtin(fname, args, ctx, node)
        if fname in _CLOCKED:
            self.unsupported(f"{fname[0].lower() + fname[1:]}(): synchronous (clocked) "
                             "equations are not supported by the exporter", ctx, node)
        if fname in _ARRAY_BUILTINS and not (fname in ("Min", "Max") and len(args) == 2):
            self.unsupported(f"{fname.lower()}() inside a function (the array built-ins are "
                             "expanded in model equations only)", ctx, node)
        if fname in _MATH:
            values = [self.value(a, ctx) for a in args]
            if fname == "Integer" and len(values) == 1 and self.is_integer(values[0]):
                return values[0]   # Integer(e) of an enumeration: its ordinal
            return self.shaped(ctx, node, arrays.elementwise,
                               lambda *xs: ir.Call(fname.lower(), xs), *values)
        self.unsupported(f"built-in function {fname.lower()}()", ctx, node)

    def homotopy_actual(self, body, ctx, node) -> int:
        """The index in rumoca's arguments of homotopy(actual, simplified)'s `actual`, the
        expression that applies in simulation (MLS 3.7.4; `simplified` is the other one, which
        the initialization is solved with first).  rumoca 0.10.2 drops the argument names:
        homotopy(simplified = s, actual = a) has the arguments [s, a]; the names are read in
        the source text of the call.  Raises ModelError if they cannot be read."""
        text = self.sources.text(body.get("span"))
        names = _call_argument_names(text, "homotopy") if text is not None else None
        slots = _bound_arguments(names, ("actual", "simplified"))
        if slots is None or len(body["args"]) != 2:
            self.fail(f"homotopy(): the arguments of the call cannot be matched to actual and "
                      f"simplified (rumoca {rumoca.version()} drops their names, and the source "
                      f"text of the call {text!r} does not show them); write homotopy(actual, "
                      f"simplified) with two positional arguments", ctx, node)
        return slots["actual"]

    def event_builtin(self, fname: str, args: list, ctx, node):
        """initial(), terminal(), edge(b), change(v), sample(start, interval) and
        delay(expr, delayTime[, delayMax]) outside functions; in an algorithm section, the
        model's value, read by the algorithm's function."""
        name = fname.lower()
        if ctx.algorithm is not None:
            model_value = self.event_builtin(fname, args, ctx.but(function=None, algorithm=None),
                                             node)
            return self.algorithm_read(model_value, ctx, node)
        if ctx.function is not None:
            self.unsupported(f"{name}() inside a function (it needs the simulation's events and "
                             "history: call it in an equation)", ctx, node)
        if fname in ("Initial", "Terminal"):
            return ir.Phase(name)
        if fname in ("Edge", "Change"):   # rumoca has checked the operand's type and variability
            variable = self.value(args[0], ctx)
            if not isinstance(variable, ir.Ref) or variable.name not in self.variables:
                self.fail(f"{name}() of an expression: it takes a variable", ctx, node)
            if fname == "Edge":
                return ir.Op("and", (variable, ir.Op("not", (ir.Pre(variable.name, True),))))
            return ir.Op("not", (ir.Relation("==", variable, ir.Pre(variable.name, True)),))
        # rumoca has checked that start, interval and delayMax (or a delayTime without one) are
        # parameter expressions
        values = [self.expr(a, ctx) for a in args]
        if fname == "Sample":
            self.n_samples += 1
            return ir.Sample(values[0], values[1], self.n_samples - 1)
        self.n_delays += 1
        return ir.Delay(values[0], values[1], values[-1], self.n_delays - 1)

    def is_integer(self, e) -> bool:
        if isinstance(e, ir.Const):
            return e.type == ir.INTEGER
        if isinstance(e, (ir.Ref, ir.Pre)):
            return e.name in self.variables and self.variables[e.name].type == ir.INTEGER
        return False

    def array_builtin(self, fname, args, ctx, node):
        """The array functions of MLS 10.3 and 10.6 (outside function bodies)."""
        def size_argument(a, what):
            n = self.known(self.expr(a, ctx), ctx, node, f"the {what} of {fname.lower()}()")
            if int(n) != n or n < 0:
                self.fail(f"{fname.lower()}() needs a non-negative Integer {what}, not {n}", ctx, node)
            return int(n)

        if fname in ("Sum", "Product", "Min", "Max"):
            values = [self.value(a, ctx) for a in args]
            if len(values) == 2 and fname in ("Min", "Max"):
                return self.shaped(ctx, node, arrays.elementwise,
                                   lambda a, b: ir.Call(fname.lower(), (a, b)), *values)
            if len(values) != 1:
                self.fail(f"{fname.lower()}() with {len(values)} arguments", ctx, node)
            if not isinstance(values[0], arrays.Array):
                return values[0]
            op = {"Sum": "+", "Product": "*", "Min": "min", "Max": "max"}[fname]
            return self.shaped(ctx, node, arrays.reduce, op, values[0])
        if fname in ("Fill", "Zeros", "Ones"):
            dims = args[1:] if fname == "Fill" else args
            shape = tuple(size_argument(a, "size") for a in dims)
            filler = {"Zeros": ir.Const(0, ir.INTEGER), "Ones": ir.Const(1, ir.INTEGER)}.get(fname)
            return arrays.fill(filler if filler is not None else self.value(args[0], ctx), shape)
        if fname == "Identity":
            return arrays.identity(size_argument(args[0], "size"))
        if fname == "Linspace":
            x1, x2 = self.expr(args[0], ctx), self.expr(args[1], ctx)
            return self.shaped(ctx, node, arrays.linspace, x1, x2,
                               size_argument(args[2], "number of points"))
        if fname == "Cat":
            dim = size_argument(args[0], "dimension")
            return self.shaped(ctx, node, arrays.concatenate, dim,
                               [self.value(a, ctx) for a in args[1:]])
        operation = {"Transpose": arrays.transpose, "Diagonal": arrays.diagonal,
                     "Cross": arrays.cross, "OuterProduct": arrays.outer_product}[fname]
        values = [self.value(a, ctx) for a in args]
        if not all(isinstance(v, arrays.Array) for v in values):
            self.fail(f"{fname.lower()}() of a scalar", ctx, node)
        return self.shaped(ctx, node, operation, *values)
