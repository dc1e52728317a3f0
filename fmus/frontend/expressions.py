"""The translator's expressions: rumoca's expression trees into `ir` expressions (one per element
of an array expression), with the checks of what must be known at translation (subscripts,
parameters a structure depends on)."""
from __future__ import annotations

import itertools
import math

from .. import ir
from ..errors import ModelError
from . import arrays
from .nodes import (
    _BINARY_OPS,
    _RELATIONS,
    _STRING,
    Context,
    OutOfRange,
    _is_string,
    _subscript_text,
    fold,
    tag,
)


class Expressions:
    """Methods of the translator (`translator.Translator`); they use its state and each other."""

    def type_of(self, e) -> str:
        """The type of a model-context scalar expression (for an algorithm's inputs)."""
        if isinstance(e, (ir.Ref, ir.Pre)) and e.name in self.variables:
            return self.variables[e.name].type
        if isinstance(e, ir.Element):
            return self.variables[self.arrays[e.base][1][0]].type
        if isinstance(e, ir.Const):
            return e.type
        return ir.REAL

    def value(self, node, ctx: Context):
        """A scalar IR expression, or an arrays.Array of them for an array-valued expression
        (outside functions)."""
        kind, body = tag(node)
        method = getattr(self, "expr_" + kind, None)
        if method is None:
            self.unsupported(f"expression '{kind}'", ctx, node)
        return method(body, ctx, node)

    def expr(self, node, ctx: Context):
        """A scalar IR expression; raises ModelError for an array or a String."""
        value = self.value(node, ctx)
        if isinstance(value, arrays.Array):
            self.fail(f"an array {arrays.shape_text(value.shape)} where a scalar is expected",
                      ctx, node)
        if _is_string(value):
            self.fail("a String value where a number is expected (String parameters can be "
                      "compared and joined with +)", ctx, node)
        return value

    def shaped(self, ctx, node, operation, *args):
        """operation(*args) of arrays.py, its shape errors reported at the source."""
        try:
            return operation(*args)
        except arrays.ShapeError as exc:
            self.fail(str(exc), ctx, node)
        except IndexError as exc:
            self.fail(str(exc), ctx, node, OutOfRange)

    def known(self, e, ctx, node, what: str, parameters: bool = True):
        """The value of e when the model is translated: e may use constants and (if
        `parameters`) parameters, which are then evaluated and exported as constants.  Raises
        ModelError naming `what` if e depends on anything else."""
        values = {}
        for n in ir.walk(e):
            if isinstance(n, ir.Ref):
                var = self.variables.get(n.name)
                allowed = ("constant", "parameter") if parameters else ("constant",)
                if var is None or var.variability not in allowed:
                    self.fail(f"{what} must be known when the model is translated, but "
                              f"{n.name} is {'time' if var is None else 'a ' + var.variability + ' variable'}",
                              ctx, node)
                values[n.name] = self.known_variable(n.name, ctx, node, what)
            elif not isinstance(n, (ir.Const, ir.Op, ir.Call, ir.If, ir.Relation)):
                self.fail(f"{what} must be known when the model is translated", ctx, node)
        try:
            return ir.evaluate(e, values)
        except (TypeError, ValueError, ZeroDivisionError, OverflowError):
            self.fail(f"{what} cannot be evaluated when the model is translated", ctx, node)

    def known_variable(self, name: str, ctx, node, what: str):
        """Value of a constant or parameter from its declaration; a parameter is marked
        structural (exported as a constant: the translation used its value)."""
        if name in self._known:
            if self._known[name] is None:
                self.fail(f"{what}: {name} depends on itself", ctx, node)
            return self._known[name]
        self._known[name] = None
        var = self.variables[name]
        base = var.array or name
        raw = self.flat["variables"][base]
        declared = raw.get("binding") if raw.get("binding") is not None else raw.get("start")
        if declared is None:
            self.fail(f"{what}: {name} has no value", ctx, node)
        names = self.arrays[base][1] if var.array else [name]
        element = self.per_element(declared, names, ctx, f"value of {base}")[names.index(name)]
        value = self.known(element, ctx, node, what)
        if var.type == ir.INTEGER:
            value = int(value)
        self._known[name] = value
        if var.variability == "parameter":
            self.structural.add(name)
        return value

    def subscript(self, s, ctx):
        """A subscript in a function body: an IR expression, or None for `:`."""
        kind, body = tag(s)
        if kind == "Index":
            return ir.Const(body["value"], ir.INTEGER)
        if kind == "Expr":
            return fold(self.expr(body["expr"], ctx.but(argument=False)))
        if kind == "Colon":
            return None
        self.unsupported(f"subscript '{kind}'", ctx)

    def model_subscript(self, s, ctx, node, of_variable=False):
        """A subscript outside functions: an int, a tuple of ints (a vector of indices, e.g.
        a range), None for `:`, or an Integer IR expression known only at run time.  Constants
        are substituted; inside der() and pre() parameters too (ctx.static), and in a
        subscript of an array of variables (`of_variable`): which variable an equation holds
        is its structure, fixed when the model is translated (`x[n]` with the `n` of
        `Real x[n]`, an element index reduction may have to differentiate), so those
        parameters become structural.  A subscript of a parameter array (`ratios[gear_start]`)
        stays one of run time and its parameters tunable; so does one of a parameter computed
        at initialization (fixed = false), not known at translation."""
        kind, body = tag(s)
        if kind == "Index":
            return int(body["value"])
        if kind == "Colon":
            return None
        if kind != "Expr":
            self.unsupported(f"subscript '{kind}'", ctx)
        value = self.value(body["expr"], ctx)
        if isinstance(value, arrays.Array):
            return tuple(int(self.known(x, ctx, node, "a vector of subscripts")) for x in value.items)
        value = fold(value)
        if not isinstance(value, ir.Const) and (ctx.static or self._only_constants(value) or (
                of_variable and self._only_parameters(value))):
            value = ir.Const(self.known(value, ctx, node, "the subscript"), ir.INTEGER)
        return int(value.value) if isinstance(value, ir.Const) else value

    def _only_constants(self, e) -> bool:
        return all(isinstance(n, (ir.Const, ir.Op, ir.Call)) or (
            isinstance(n, ir.Ref) and n.name in self.variables
            and self.variables[n.name].variability == "constant") for n in ir.walk(e))

    def _only_parameters(self, e) -> bool:
        """Whether e is made of literals, constants and parameters known at translation."""
        def known(var):
            return var.variability == "constant" or (var.variability == "parameter"
                                                     and var.fixed is not False)
        return all(isinstance(n, (ir.Const, ir.Op, ir.Call)) or (
            isinstance(n, ir.Ref) and n.name in self.variables and known(self.variables[n.name]))
            for n in ir.walk(e))

    def expr_Literal(self, body, ctx, node):
        (kind, value), = body["value"].items()
        if kind == "Integer":
            return ir.Const(int(value), ir.INTEGER)
        if kind == "Real":
            return ir.Const(float(value), ir.REAL)
        if kind == "Boolean":
            return ir.Const(bool(value), ir.BOOLEAN)
        if kind == "String":
            return ir.Const(str(value), _STRING)
        self.unsupported(f"{kind} literal", ctx, node)

    def string_value(self, name: str, ctx, node) -> str:
        """The value of a String parameter or constant, evaluated when the model is
        translated (String variables are not FMU variables)."""
        var = self.strings[name]
        if tag(var["variability"])[0] not in ("Parameter", "Constant"):
            self.unsupported(f"String variable {name} (String parameters and constants only)",
                             ctx, node)
        declared = var.get("binding") if var.get("binding") is not None else var.get("start")
        value = self.value(declared, ctx) if declared is not None else ir.Const("", _STRING)
        if not (isinstance(value, ir.Const) and value.type == _STRING):
            self.fail(f"String parameter {name} must be given by a String literal or literals "
                      "joined with +", ctx, node)
        return value.value

    def strings_operation(self, op, lhs, rhs, ctx, node):
        """A comparison or + of String values, evaluated: Strings are known when the model is
        translated."""
        if not all(isinstance(x, ir.Const) and x.type == _STRING for x in (lhs, rhs)):
            self.fail("a String value where a number is expected (String parameters can be "
                      "compared and joined with +)", ctx, node)
        if op == "Add":
            return ir.Const(lhs.value + rhs.value, _STRING)
        if op not in _RELATIONS:
            self.fail(f"operator {op} on Strings", ctx, node)
        return ir.Const(ir.evaluate(ir.Relation(_RELATIONS[op], lhs, rhs), {}), ir.BOOLEAN)

    def expr_Binary(self, body, ctx, node):
        op = body["op"]
        lhs, rhs = self.value(body["lhs"], ctx), self.value(body["rhs"], ctx)
        if _is_string(lhs) or _is_string(rhs):
            return self.strings_operation(op, lhs, rhs, ctx, node)
        if op in _RELATIONS:
            if isinstance(lhs, arrays.Array) or isinstance(rhs, arrays.Array):
                self.fail("a relation between arrays", ctx, node)
            event = None
            if not ctx.no_event and (ctx.function is None or ctx.algorithm is not None) and (
                    self.continuous(lhs) or self.continuous(rhs)):
                if op in ("Eq", "Neq"):
                    self.unsupported("== or <> on a continuous Real expression", ctx, node)
                timed = self.time_relation(_RELATIONS[op], lhs, rhs)
                if timed is not None:
                    self.n_time_events += 1
                    return ir.Relation(*timed, time_event=self.n_time_events - 1)
                event = self.n_relations
                self.n_relations += 1
            return ir.Relation(_RELATIONS[op], lhs, rhs, event)
        if op not in _BINARY_OPS:
            self.unsupported(f"operator {op}", ctx, node)
        if isinstance(lhs, arrays.Array) or isinstance(rhs, arrays.Array):
            return self.array_binary(op, lhs, rhs, ctx, node)
        return ir.Op(_BINARY_OPS[op], (lhs, rhs))

    def array_binary(self, op, lhs, rhs, ctx, node):
        """An operator with an array operand (MLS 10.6): elementwise, or the matrix product
        and power."""
        symbol = _BINARY_OPS[op]
        scalar_operand = not isinstance(lhs, arrays.Array) or not isinstance(rhs, arrays.Array)
        if op == "Mul" and not scalar_operand:
            return self.shaped(ctx, node, arrays.matmul, lhs, rhs)
        if op == "Div" and isinstance(rhs, arrays.Array):
            self.fail("division by an array (use ./ for elementwise division)", ctx, node)
        if op == "Exp" and not scalar_operand:
            self.fail("^ between arrays (use .^ for elementwise powers)", ctx, node)
        if op == "Exp" and isinstance(lhs, arrays.Array):
            power = self.known(rhs, ctx, node, "the exponent of a matrix power")
            if int(power) != power or power < 0:
                self.fail(f"a matrix power needs a non-negative Integer exponent, not {power}",
                          ctx, node)
            return self.shaped(ctx, node, arrays.power, lhs, int(power))
        if op in ("Add", "Sub") and scalar_operand:
            self.fail(f"{'+' if op == 'Add' else '-'} between an array and a scalar (use "
                      f"{'.+' if op == 'Add' else '.-'} for elementwise)", ctx, node)
        return self.shaped(ctx, node, arrays.elementwise, lambda a, b: ir.Op(symbol, (a, b)),
                           lhs, rhs)

    def time_relation(self, op: str, lhs, rhs):
        """(op, time, threshold) of a relation between time and a discrete-time expression
        (time written on the left: `T <= time` is `time >= T`), a time event; else None."""
        mirrored = {"<": ">", "<=": ">=", ">": "<", ">=": "<="}
        if self.is_time(lhs) and not self.continuous(rhs):
            return op, lhs, rhs
        if self.is_time(rhs) and not self.continuous(lhs):
            return mirrored[op], rhs, lhs
        return None

    def is_time(self, e) -> bool:
        """Whether e is `time` (or, in an algorithm section, the local that reads it)."""
        if isinstance(e, ir.Local):
            e = self._local_sources.get(e.name)
        return e == ir.Ref("time")

    def continuous(self, e) -> bool:
        """Whether e can change between events (so a relation on it needs an event indicator)."""
        for n in ir.walk(e):
            if isinstance(n, (ir.Der, ir.Delay)) or (isinstance(n, ir.Ref) and n.name == "time"):
                return True
            if isinstance(n, ir.Local) and n.name in self._local_sources:   # an algorithm's
                if self.continuous(self._local_sources[n.name]):
                    return True
            if isinstance(n, ir.Ref):
                v = self.variables[n.name]
                if v.type == ir.REAL and v.variability == "continuous":
                    return True
            if isinstance(n, ir.Element) and self.continuous(ir.Ref(self.arrays[n.base][1][0])):
                return True
            if isinstance(n, ir.FunctionCall) and any(
                    self.continuous(a) for a in n.args if not isinstance(a, ir.ArrayArg)):
                return True
        return False

    def expr_Unary(self, body, ctx, node):
        op = body["op"]
        arg = self.value(body["rhs"], ctx)
        if op in ("Plus", "DotPlus"):
            return arg
        if op in ("Minus", "DotMinus"):
            symbol = "neg"
        elif op == "Not":
            symbol = "not"
        else:
            self.unsupported(f"unary operator {op}", ctx, node)
        return arrays.elementwise(lambda a: ir.Op(symbol, (a,)), arg)

    def expr_If(self, body, ctx, node):
        """An if-expression.  A subscript out of range is an error only in a branch that can
        be taken (MLS 3.6.5 evaluates the branch selected): `if i == n then 0 else T[i + 1]`
        in a for-equation.  A branch that raises it is dropped if its condition, or an earlier
        one's, is decided when the model is translated (constants and parameters, which then
        become structural), and is refused otherwise.  So is a branch with a construct the
        exporter refuses (a String function of `if tableOnFile then ... else false`)."""
        counts = self.event_counts()
        branches = list(body["branches"]) + [(None, body["else_branch"])]
        try:
            return self.if_value(branches, ctx, node)
        except ModelError as exc:   # out of range, or a construct refused, in some branch
            error = exc
        # deciding conditions makes their parameters structural: only if that drops a branch
        # the exporter refused (else the error is the model's, and nothing is changed)
        before = set(self.structural), dict(self._known)
        self.set_event_counts(counts)   # the branches are translated again, numbered anew
        live = []
        for c, v in branches:
            if c is None:
                live.append((c, v))
                break
            taken = self.decided_node(c, ctx, node)
            if taken is True:      # this branch is the value: the later ones are never taken
                live.append((None, v))
                break
            if taken is None:
                live.append((c, v))
        self.set_event_counts(counts)
        refused = not isinstance(error, OutOfRange)
        if refused and len(live) == len(branches):
            self.structural, self._known = before
            raise error
        try:
            return self.if_value(live, ctx, node)
        except ModelError as again:
            if refused:
                self.structural, self._known = before
                raise error from None
            if not isinstance(again, OutOfRange):
                raise
            raise ModelError(f"{error}, in a branch of an if-expression that may be taken (its "
                             "condition is known only at run time)") from None

    def decided_node(self, c, ctx, node):
        """decided() of the condition node c, each side of its `and` and `or` on its own: a
        side the exporter refuses is undecided (`tableOnFile and not isEmpty(fileName)` is
        false with tableOnFile = false, whatever isEmpty takes)."""
        kind, body = tag(c)
        if kind == "Binary" and body["op"] in ("And", "Or"):
            return _either([self.decided_node(body[k], ctx, node) for k in ("lhs", "rhs")],
                           body["op"] == "Or")
        try:
            return self.decided(self.expr(c, ctx), ctx, node)
        except ModelError:
            return None

    def decided(self, condition, ctx, node):
        """The value of a condition made of constants and parameters (evaluated when the model
        is translated), or None if it depends on anything else.  `a and b` is false where one
        side is decided false, `a or b` true where one is decided true, whatever the other."""
        if isinstance(condition, ir.Op) and condition.op in ("and", "or"):
            return _either([self.decided(a, ctx, node) for a in condition.args],
                           condition.op == "or")
        for n in ir.walk(condition):
            if isinstance(n, ir.Ref):
                var = self.variables.get(n.name)
                if var is None or var.variability not in ("constant", "parameter"):
                    return None
            elif not isinstance(n, (ir.Const, ir.Op, ir.Call, ir.If, ir.Relation)):
                return None
        try:
            return bool(self.known(condition, ctx, node, "the condition of an if-expression"))
        except ModelError:
            return None

    def if_value(self, branches, ctx, node):
        """The if-expression of branches [(condition node, value node), ..., (None, else)]."""
        conditions = [self.expr(c, ctx) for c, _ in branches if c is not None]
        values = [self.value(v, ctx) for _, v in branches]
        if not conditions:
            return values[0]
        if any(_is_string(v) for v in values):   # Strings are known at translation: so is which
            for condition, value in zip(conditions, values):
                taken = self.decided(condition, ctx, node)
                if taken is None:
                    self.fail("an if-expression with String values whose condition is known "
                              "only at run time (Strings are evaluated when the model is "
                              "translated)", ctx, node)
                if taken:
                    return value
            return values[-1]

        def choose(*chosen):
            return ir.If(tuple(zip(conditions, chosen[:-1])), chosen[-1])
        return self.shaped(ctx, node, arrays.elementwise, choose, *values)

    def expr_FunctionCall(self, body, ctx, node):
        fn, args = self.call_arguments(body, ctx, node)
        return self.call_value(fn, args, 0, ctx, node)

    def translated_function(self, name: str, ctx, node=None):
        """The ir.Function of the model's function `name`, translated on first use (a function
        may call one that rumoca lists after it)."""
        if name not in self.functions and name in self.flat.get("functions", {}):
            if name in self._translating:
                self.unsupported(f"recursive function {name}", ctx, node)
            self._translating.add(name)
            try:   # (a refusal inside a branch never taken is dropped: expr_If)
                self.functions[name] = self.function(name, self.flat["functions"][name])
            finally:
                self._translating.discard(name)
        return self.functions.get(name)

    def call_arguments(self, body, ctx, node):
        """(the ir.Function called, its arguments) of a call."""
        name = body["name"]["name"]
        if body.get("is_constructor") or self.translated_function(name, ctx, node) is None:
            self.unsupported(f"call of {name} (records and unknown functions are not "
                             "supported)", ctx, node)
        fn = self.functions[name]
        self.check_argument_count(name, len(body["args"]), len(fn.inputs), ctx, node)
        args = []
        for a, formal in zip(body["args"], fn.inputs):
            if ctx.function is not None:
                value = self.expr(a, ctx.but(argument=formal.ndims > 0))
            else:
                value = self.value(a, ctx)
                if isinstance(value, arrays.Array):
                    value = value.origin if value.origin is not None else ir.ArrayArg(
                        None, value.shape, None, value.items)
            if formal.ndims and not isinstance(value, ir.ArrayArg):
                self.unsupported(f"argument {formal.name} of {name} must be an array", ctx, node)
            if not formal.ndims and isinstance(value, ir.ArrayArg):
                self.fail(f"argument {formal.name} of {name} must be a scalar", ctx, node)
            args.append(value)
        return fn, tuple(args)

    def check_argument_count(self, name: str, given: int, inputs: int, ctx, node):
        """Refuses a call of `name` with another number of arguments than its inputs."""
        if given != inputs:
            self.unsupported(f"call of {name} with {given} arguments for {inputs} inputs "
                             "(defaults and named arguments are not supported)", ctx, node)

    def call_value(self, fn: ir.Function, args: tuple, output: int, ctx, node):
        """The value of output number `output` of a call: a scalar FunctionCall, or (an array
        output, outside function bodies) an Array of its elements."""
        formal = fn.outputs[output]
        if not formal.ndims:
            return ir.FunctionCall(fn.name, args, output)
        if ctx.function is not None:
            self.unsupported(f"the array output {formal.name} of {fn.name} inside a function "
                             "(assign it in a model equation)", ctx, node)
        shape = self.output_shape(fn, formal, args, ctx, node)
        return arrays.Array(shape, tuple(ir.FunctionCall(fn.name, args, output, k)
                                         for k in range(math.prod(shape))))

    def output_shape(self, fn: ir.Function, output: ir.FunctionArg, args: tuple, ctx,
                     node) -> tuple:
        """The shape of an array output of a call of fn with args: its size expressions
        (function() admits literals, scalar Integer inputs and size() of array inputs) with
        each size() the argument's and each Integer input the argument's value, which must be
        known at translation (a parameter: it becomes structural)."""
        given = {formal.name: arg for formal, arg in zip(fn.inputs, args)}

        def size(e):
            if isinstance(e, ir.Size):
                return ir.Const(given[e.name].shape[e.dim - 1], ir.INTEGER)
            if isinstance(e, ir.Local):
                return ir.Const(int(self.known(given[e.name], ctx, node,
                                               f"the size of output {output.name} of {fn.name}")),
                                ir.INTEGER)
            if isinstance(e, ir.Op):
                return ir.Op(e.op, tuple(size(a) for a in e.args))
            if isinstance(e, ir.Call):
                return ir.Call(e.name, tuple(size(a) for a in e.args))
            return e
        return tuple(int(fold(size(n)).value) for n in output.shape)

    def expr_Array(self, body, ctx, node):
        """An array constructor {a, b, ...} (MLS 10.4: a new first dimension), or a matrix
        constructor, which rumoca gives as rows ("Horizontal", [a, b]) inside a column
        ("Vertical", [r1; r2]): concatenation along the second and the first dimension
        (MLS 10.4.2), not nesting."""
        elements = body["elements"]
        concatenated = {"Horizontal": 2, "Vertical": 1}.get(body.get("kind"))
        if ctx.function is None:
            values = [self.value(e, ctx) for e in elements]
            if concatenated:
                return self.shaped(ctx, node, arrays.matrix_concatenation, concatenated, values)
            return self.shaped(ctx, node, arrays.stack, values)
        if not ctx.argument:
            self.unsupported("an array literal outside a function argument", ctx, node)
        if concatenated:
            return self.function_matrix(concatenated, elements, ctx, node)
        rows = [self.expr(e, ctx) for e in elements]
        if rows and isinstance(rows[0], ir.ArrayArg):
            shape = (len(rows),) + rows[0].shape
            flat_elements = tuple(x for r in rows for x in r.elements)
        else:
            shape = (len(rows),)
            flat_elements = tuple(rows)
        return ir.ArrayArg(None, shape, None, flat_elements)

    def function_matrix(self, dim, elements, ctx, node):
        """A matrix constructor in a function's argument: concatenated here, so its blocks
        must be scalars or constructors themselves (not whole arrays of the function)."""
        blocks = []
        for e in elements:
            value = self.expr(e, ctx)
            if isinstance(value, ir.ArrayArg) and value.base is None and not value.row:
                blocks.append(arrays.Array(value.shape, value.elements))
            elif isinstance(value, ir.ArrayArg):
                self.unsupported("a matrix constructor [...] of a whole array inside a "
                                 "function (write the elements)", ctx, node)
            else:
                blocks.append(value)
        matrix = self.shaped(ctx, node, arrays.matrix_concatenation, dim, blocks)
        return ir.ArrayArg(None, matrix.shape, None, matrix.items)

    def expr_Range(self, body, ctx, node):
        if ctx.function is not None:
            self.unsupported("a range outside a for-loop", ctx, node)
        bounds = [self.known(self.expr(body[k], ctx), ctx, node, "a range")
                  for k in ("start", "step", "end") if body.get(k) is not None]
        start, stop = bounds[0], bounds[-1]
        step = bounds[1] if len(bounds) == 3 else 1
        if step == 0:
            self.fail("a range with step 0", ctx, node)
        count = max(0, math.floor((stop - start) / step + 1e-12) + 1)
        integer = all(isinstance(b, int) for b in bounds)
        return arrays.Array((count,), tuple(
            ir.Const(start + k * step, ir.INTEGER) if integer else ir.Const(float(start + k * step))
            for k in range(count)))

    def expr_ArrayComprehension(self, body, ctx, node):
        """{e for i in range} (MLS 10.4.2.1): the vector of e at each value of i, a range
        known when the model is translated (its parameters become structural)."""
        if ctx.function is not None or len(body["indices"]) != 1 or body.get("filter"):
            self.unsupported("an array comprehension other than {e for i in range} outside "
                             "functions", ctx, node)
        index = body["indices"][0]
        values = self.value(index["range"], ctx)
        if not isinstance(values, arrays.Array) or len(values.shape) != 1 or not all(
                isinstance(v, ir.Const) and v.type == ir.INTEGER for v in values.items):
            self.unsupported("an array comprehension over other than an Integer range", ctx, node)
        items = []
        for v in values.items:
            value = self.value(body["expr"], ctx.but(binders={**(ctx.binders or {}),
                                                              index["name"]: v.value}))
            if isinstance(value, arrays.Array):
                self.unsupported("an array comprehension of arrays", ctx, node)
            items.append(value)
        return arrays.Array((len(items),), tuple(items))

    def expr_Index(self, body, ctx, node):
        if ctx.function is not None:
            base = self.expr(body["base"], ctx.but(argument=False))
            subs = tuple(self.subscript(s, ctx) for s in body["subscripts"])
            if isinstance(base, ir.Local):
                return ir.LocalElement(base.name, subs)
            self.unsupported("indexing an expression", ctx, node)
        base = self.value(body["base"], ctx)
        subs = [self.model_subscript(s, ctx, node) for s in body["subscripts"]]
        if not isinstance(base, arrays.Array):
            self.fail("a subscript on a scalar", ctx, node)
        if any(not (s is None or isinstance(s, (int, tuple))) for s in subs):
            self.unsupported("a subscript known only at run time on an array expression", ctx, node)
        return self.shaped(ctx, node, arrays.select, base, subs)

    def expr_VarRef(self, body, ctx, node):
        name = body["name"]["name"]
        if ctx.binders and name in ctx.binders:
            return ir.Const(ctx.binders[name], ir.INTEGER)
        if name in self.strings and not body["subscripts"]:
            return ir.Const(self.string_value(name, ctx, node), _STRING)
        if name in self.enum_literals and name not in self.variables:
            return ir.Const(self.enum_literals[name], ir.INTEGER)
        if ctx.algorithm is not None and name not in {
                a.name for a in ctx.function.inputs + ctx.function.outputs + ctx.function.locals}:
            model_value = self.expr_VarRef(body, ctx.but(function=None, algorithm=None), node)
            return self.algorithm_read(model_value, ctx, node)
        if ctx.function is not None:
            subs = [self.subscript(s, ctx) for s in body["subscripts"]]
            fn = ctx.function
            known = {a.name: a for a in fn.inputs + fn.outputs + fn.locals}
            if name not in known:
                self.unsupported(f"reference to {name} inside function {fn.name} (only its "
                                 "inputs, outputs and locals)", ctx, node)
            if subs:
                return ir.LocalElement(name, tuple(subs))
            if known[name].ndims and ctx.argument:
                return ir.ArrayArg(name, tuple(known[name].shape), None)
            return ir.Local(name)
        if name == "time":
            return ir.Ref("time")
        subscripts = body["subscripts"]
        if name in self.variables and not subscripts:
            return ir.Ref(name)
        if name not in self.arrays:
            self.unsupported(f"reference to {name}{'[...]' if subscripts else ''} (not a "
                             "variable of the flat model)", ctx, node)
        shape, elements = self.arrays[name]
        whole = arrays.Array(shape, tuple(ir.Ref(e) for e in elements), ir.ArrayArg(name, shape))
        if not subscripts:
            return whole
        of_variable = bool(elements) and self.variables[elements[0]].variability not in (
            "parameter", "constant")
        subs = [self.model_subscript(s, ctx, node, of_variable) for s in subscripts]
        if len(subs) > len(shape):
            self.fail(f"{name} with {len(subs)} subscripts for {len(shape)} dimensions", ctx, node)
        subs += [None] * (len(shape) - len(subs))
        row = subs[0] if len(shape) == 2 and subs[1] is None else None
        if all(s is None or isinstance(s, (int, tuple)) for s in subs):
            try:
                result = arrays.select(whole, subs)
            except IndexError:
                self.fail(f"subscript {_subscript_text(subs)} out of range for {name}"
                          f"{list(shape)}", ctx, node, OutOfRange)
            if isinstance(row, int):
                return arrays.Array(result.shape, result.items,
                                    ir.ArrayArg(name, shape[1:], ir.Const(row, ir.INTEGER)))
            return result
        # Subscripts known only at run time (`ratios[gear]`, `k[surface, :]`): elements read
        # through a run-time offset.
        positions = [tuple(range(1, n + 1)) if s is None else s if isinstance(s, tuple)
                     else None for s, n in zip(subs, shape)]
        for s, n in zip(subs, shape):
            if isinstance(s, int) and not 1 <= s <= n:
                self.fail(f"subscript {s} out of range for {name}{list(shape)}", ctx, node,
                          OutOfRange)
        fixed = [p if p is not None else (None,) for p in positions]
        items = tuple(ir.Element(name, shape, tuple(
            ir.Const(s, ir.INTEGER) if isinstance(s, int) else s if c is None else ir.Const(c, ir.INTEGER)
            for s, c in zip(subs, combo))) for combo in itertools.product(*fixed))
        kept = [len(p) for s, p in zip(subs, positions) if s is None or isinstance(s, tuple)]
        if not kept:
            return items[0]
        origin = ir.ArrayArg(name, shape[1:], row) if row is not None else None
        return arrays.Array(tuple(kept), items, origin)


def _either(sides: list, deciding: bool):
    """The value of `a or b` (deciding True) or `a and b` (deciding False) from its sides'
    decided values (True, False, None: undecided): `deciding` if one side is, None if one side
    is undecided and none decides it, the other value otherwise."""
    if deciding in sides:
        return deciding
    return None if None in sides else not deciding
