"""The translator's algorithms and functions: Modelica functions into `ir.Function`s, and a
model's algorithm section into a function of the model variables it reads."""
from __future__ import annotations

from .. import ir
from ..errors import ModelError
from . import arrays
from .nodes import (
    AlgorithmSection,
    Context,
    _assigned_before_read,
    _zero,
    first_span,
    fold,
    tag,
)

CHECKED = "fmus_checked"   # the output given to a function without outputs (checks())


class Algorithms:
    """Methods of the translator (`translator.Translator`); they use its state and each other."""

    def algorithm(self, section: dict, name: str) -> list:
        """An algorithm section as the equations `(v1, v2, ...) = f(inputs)` of a function
        made of its statements (MLS 11.1): inputs are the model variables it reads and the
        values its outputs start from (pre(v) for a discrete variable, else its start
        value).  Its relations generate events like those of equations."""
        where = self.sources.location(section.get("span"))
        function = ir.Function(name=f"{self.model_name}.{name}", inputs=[], outputs=[],
                               locals=[], body=[], location=where)
        outputs, starts = {}, []
        # an array the algorithm assigns is its elements (Blocks.Sources.RadioButtonSource's
        # pre_reset := pre(reset))
        targets = [element for ref in section["outputs"] for element in
                   (self.arrays[ref["name"]][1] if ref["name"] not in self.variables
                    and ref["name"] in self.arrays else [ref["name"]])]
        for target in targets:
            if target in outputs:   # rumoca lists a variable once per assignment
                continue
            k = len(outputs)
            if target not in self.variables:
                self.unsupported(f"an algorithm assigning {target} (not a variable)",
                                 Context(where=where), section)
            var = self.variables[target]
            local = f"out{k + 1}"
            outputs[target] = local
            function.outputs.append(ir.FunctionArg(local, var.type, 0))
            function.inputs.append(ir.FunctionArg(f"{local}_start", var.type, 0))
            function.body.append(ir.Statement("assign", ir.Local(local), ir.Local(f"{local}_start")))
            discrete = var.type != ir.REAL or var.variability == "discrete"
            starts.append(ir.Pre(target) if discrete else
                          var.start if var.start is not None else ir.Const(0.0))
        scope = AlgorithmSection(function, outputs, {})
        ctx = Context(where=where, function=function, algorithm=scope, top=scope)
        function.body += self.statements(section["statements"], ctx)
        self.functions[function.name] = function
        statements = function.body[len(outputs):]
        for k, (target, local) in enumerate(outputs.items()):
            if _assigned_before_read(statements, local):
                # The value the output starts from is overwritten before anything reads it:
                # pass a constant, so that the equation does not depend on pre(v) or v.start
                # (in an initial algorithm, where pre(v) of a variable the algorithm gives is
                # v itself, `v = f(pre(v), ...)` would otherwise be an implicit equation).
                starts[k] = _zero(self.variables[target].type)
        args = tuple(starts) + tuple(scope.reads)
        result = []
        for k, target in enumerate(outputs):
            residual = ir.Op("-", (ir.Ref(target), ir.FunctionCall(function.name, args, k)))
            result.append(ir.Equation(residual, where, f"{target} := ... (algorithm)"))
        return result

    def algorithm_read(self, value, ctx, node):
        """The local of the algorithm function that stands for a value it reads."""
        scope = ctx.algorithm
        if isinstance(value, arrays.Array) and not ctx.argument:
            # outside a call's arguments an array is its elements (an assignment of the
            # whole array, a when-condition of a vector): each read on its own
            return arrays.Array(value.shape, tuple(self.algorithm_read(item, ctx, node)
                                                   for item in value.items))
        if isinstance(value, arrays.Array):
            value = value.origin if value.origin is not None else ir.ArrayArg(
                None, value.shape, None, value.items)
        if isinstance(value, ir.Ref) and value.name in scope.outputs:
            return ir.Local(scope.outputs[value.name])
        if value not in scope.reads:
            local = f"in{len(scope.reads) + 1}"
            scope.reads[value] = local
            if isinstance(value, ir.ArrayArg):
                type_ = self.variables[self.arrays[value.base][1][0]].type if value.base else ir.REAL
                scope.function.inputs.append(ir.FunctionArg(local, type_, len(value.shape),
                                                            value.shape))
            else:
                scope.function.inputs.append(ir.FunctionArg(
                    local, ir.BOOLEAN if isinstance(value, ir.Relation) else self.type_of(value), 0))
            self._local_sources[local] = value
        local = scope.reads[value]
        if isinstance(value, ir.ArrayArg):
            return ir.ArrayArg(local, value.shape, None)
        return ir.Local(local)

    def function(self, name: str, fn: dict) -> ir.Function:
        ctx = Context(where=self.sources.location(first_span(fn)))
        if fn.get("external"):
            return self.external_function(name, fn, ctx)
        function = ir.Function(name=name, inputs=[], outputs=[], locals=[], body=[],
                               location=ctx.where)
        fctx = ctx.but(function=function, no_event=True)
        for a in fn["inputs"]:
            function.inputs.append(self.function_arg(a, fctx))
        body = []
        for a in fn["outputs"]:
            output = self.function_arg(a, fctx)
            if not all(_size_of_inputs(n, function.inputs) for n in output.shape):
                self.unsupported(f"output {a['name']} of function {name}: an array output "
                                 "needs a size given by literals, Integer inputs and size() of "
                                 "array inputs", ctx)
            function.outputs.append(output)
            if a.get("default") is not None:
                body.append(ir.Statement("assign", ir.Local(output.name),
                                         self.expr(a["default"], fctx)))
        for a in fn.get("locals", []):
            local = self.function_arg(a, fctx)
            function.locals.append(local)
            if a.get("default") is not None:
                body.append(ir.Statement("assign", ir.Local(local.name),
                                         self.expr(a["default"], fctx)))
        function.body = body + self.statements(fn["body"], fctx)
        if not fn["outputs"]:
            # A pure function without outputs only checks its inputs (its asserts): it is given
            # one, true where the checks pass, so that a call is a condition (checks()).
            function.outputs.append(ir.FunctionArg(CHECKED, ir.BOOLEAN, 0))
            function.body.append(ir.Statement("assign", ir.Local(CHECKED), ir.Const(True, ir.BOOLEAN)))
        first_order = [d for d in fn.get("derivatives", []) if d.get("order", 1) == 1]
        if first_order:
            function.derivative = (first_order[0]["derivative_function"]["name"],
                                   tuple(first_order[0]["inputs"]))
        return function

    def function_arg(self, a: dict, ctx: Context, external: bool = False) -> ir.FunctionArg:
        """An input, output or local of a function; an external one's may be a String or an
        external object too."""
        tname = a["type_name"]
        if (a.get("effective_type") or {}).get("canonical_type") in self.flat.get(
                "enumeration_type_roots", []):
            tname = ir.INTEGER   # an enumeration: its ordinal
        if external and a.get("type_class") == "Class" and any(
                self.flat.get("functions", {}).get(c, {}).get("external")
                for c in _scopes(tname, ctx.function.name)):
            tname = ir.OBJECT   # its constructor is the external function of the class's name
        if not (tname in (ir.REAL, ir.INTEGER, ir.BOOLEAN) or (
                external and tname in (ir.STRING, ir.OBJECT))):
            self.unsupported(f"function argument {a['name']} of type {tname}", ctx)
        shape = []
        for s in a.get("shape_expr", []):
            kind, body = tag(s)
            if kind == "Index":
                shape.append(ir.Const(body["value"], ir.INTEGER))
            elif kind == "Expr":
                shape.append(self.expr(body["expr"], ctx))
            else:
                shape.append(None)
        if len(shape) > 2:
            self.unsupported(f"array {a['name']} with more than 2 dimensions", ctx)
        return ir.FunctionArg(a["name"], tname, len(shape), tuple(shape))

    def statements(self, nodes: list, ctx: Context) -> list:
        result = []
        for node in nodes:
            kind, body = tag(node)
            if kind == "Assignment" and _assigns_model_variable(body["comp"], ctx):
                target = self.algorithm_target(body["comp"], ctx, node)
                if not isinstance(target, arrays.Array):
                    result.append(ir.Statement("assign", target, self.expr(body["value"], ctx)))
                    continue
                value = self.value(body["value"], ctx)
                if not (isinstance(value, arrays.Array) and value.shape == target.shape):
                    self.fail("an array assigned in an algorithm from a value of another shape",
                              ctx, node)
                result += [ir.Statement("assign", t, v) for t, v in zip(target.items, value.items)]
            elif kind == "Assignment":
                parts = body["comp"]["parts"]
                if len(parts) != 1:
                    self.unsupported("assignment to a record field", ctx, node)
                name = parts[0]["ident"]
                arrays_of = {a.name: a.ndims for a in ctx.function.inputs + ctx.function.outputs
                             + ctx.function.locals if a.ndims}
                sliced = _range_subscript(parts[0]["subs"])
                if sliced is not None and arrays_of.get(name) == 1:
                    result += self.slice_assignment(name, sliced, body["value"], arrays_of, ctx,
                                                    node)
                    continue
                subs = tuple(self.subscript(s, ctx) for s in parts[0]["subs"])
                vkind, vbody = tag(body["value"])
                if not subs and vkind == "Array":
                    for k, element in enumerate(vbody["elements"], start=1):
                        result.append(ir.Statement("assign", ir.LocalElement(
                            name, (ir.Const(k, ir.INTEGER),)), self.expr(element, ctx)))
                    continue
                if (not subs and name in arrays_of and vkind == "BuiltinCall"
                        and vbody["function"] in ("Fill", "Zeros", "Ones")):
                    result += self.filled_vector(name, vbody, arrays_of, ctx, node)
                    continue
                value = self.expr(body["value"], ctx)
                if not subs and name in arrays_of:
                    result.append(self.array_assignment(name, value, arrays_of, ctx, node))
                    continue
                whole = _whole_arrays(value, arrays_of)
                if whole:
                    self.unsupported(f"the whole array {whole[0]} in the expression assigned to "
                                     f"{name}{'[...]' if subs else ''} (a scalar: index its "
                                     "elements)", ctx, node)
                target = ir.LocalElement(name, subs) if subs else ir.Local(name)
                result.append(ir.Statement("assign", target, value))
            elif kind == "For":
                if len(body["indices"]) != 1:
                    self.unsupported("for-loop over several indices", ctx, node)
                index = body["indices"][0]
                rkind, rng = tag(index["range"])
                if rkind != "Range":
                    self.unsupported("for-loop over something other than a range a:b:c", ctx, node)
                step = self.expr(rng["step"], ctx) if rng.get("step") else ir.Const(1, ir.INTEGER)
                ctx.function.locals.append(ir.FunctionArg(index["ident"], ir.INTEGER, 0))
                result.append(ir.Statement(
                    "for", index["ident"],
                    (self.expr(rng["start"], ctx), step, self.expr(rng["end"], ctx)),
                    body=self.statements(body["equations"], ctx)))
            elif kind == "While":
                block = body["block"]
                result.append(ir.Statement("while", value=self.expr(block["cond"], ctx),
                                           body=self.statements(block["stmts"], ctx)))
            elif kind == "If":
                branches = [(self.expr(b["cond"], ctx), self.statements(b["stmts"], ctx))
                            for b in body["cond_blocks"]]
                result.append(ir.Statement("if", branches=branches,
                                           otherwise=self.statements(body.get("else_block") or [], ctx)))
            elif kind == "FunctionCall" and self.asserts_only(body["comp"]["name"]):
                result += self.inlined_assertions(body, ctx, node)
            elif kind == "FunctionCall":
                fn, args = self.call_arguments({"name": body["comp"], "args": body["args"]},
                                               ctx, node)
                called = ir.FunctionCall(fn.name, args)
                targets = []
                for part in body["outputs"]:
                    if part is None or not part.get("parts"):
                        targets.append(None)
                        continue
                    if _assigns_model_variable(part, ctx):
                        # a model's algorithm: the target is a model variable
                        # (Blocks.Sources.TimeTable's `(a, b, nextEventScaled, last) := ...`)
                        targets.append(self.algorithm_target(part, ctx, node))
                        continue
                    if len(part["parts"]) != 1 or part["parts"][0]["subs"]:
                        self.unsupported("a function output assigned to a record field or an "
                                         "array element", ctx, node)
                    targets.append(ir.Local(part["parts"][0]["ident"]))
                if len(targets) > len(self.functions[called.name].outputs):
                    self.fail(f"{called.name} has {len(self.functions[called.name].outputs)} "
                              f"outputs, not {len(targets)}", ctx, node)
                result.append(ir.Statement("call", tuple(targets), called))
            elif kind == "When" and ctx.algorithm is not None and ctx.algorithm is ctx.top:
                result.append(self.when_statement(body, ctx, node))
            elif kind == "Assert":
                result.append(self.function_assertion(body, ctx, node))
            elif kind == "Return":
                result.append(ir.Statement("return"))
            elif kind == "Break":
                result.append(ir.Statement("break"))
            else:
                self.unsupported(f"'{kind}' statement in a function", ctx, node)
        return result

    def function_assertion(self, body: dict, ctx, node, span=None) -> ir.Statement:
        """assert(condition, message) in a function: the statement ("assert", (message parts,
        where), condition), which fails the call where the condition is false; the message's
        parts as message_parts gives them; where: `span`'s, else the assert's.  The level
        AssertionLevel.warning is refused (the runtime reports warnings of the model's own
        asserts only)."""
        condition, text, warning = self.assert_arguments(body, ctx)
        if warning:
            self.unsupported("assert(..., level = AssertionLevel.warning) in a function", ctx, node)
        parts = self.message_parts(body["message"], ctx)
        if parts is None:
            parts = (text,)
        where = self.sources.location(span or body.get("span") or first_span(node)) or ctx.where
        return ir.Statement("assert", (parts, str(where)), condition)

    def message_parts(self, node, ctx):
        """The parts of a String message joined with + from literals and String(x) of a
        number or a Boolean (MLS 3.7.2): a tuple of each literal's text and, for each
        String(x), (x, its printf conversion: %d of an Integer, %<digits>g of a Real, 6
        significant digits unless said, its minimum length and justification); None for a
        message of anything else."""
        kind, body = tag(node)
        if kind == "Literal" and "String" in body["value"]:
            return (body["value"]["String"],)
        if kind == "Binary" and body["op"] == "Add":
            lhs, rhs = self.message_parts(body["lhs"], ctx), self.message_parts(body["rhs"], ctx)
            return None if lhs is None or rhs is None else lhs + rhs
        options = (body.get("format") or {}).get("Options")
        if kind != "StringConversion" or options is None:
            return None
        try:   # a value or an option this cannot print: the message is the condition's text
            value = self.expr(body["value"], ctx)
            digits, width = options.get("significant_digits"), options.get("minimum_length")
            flags = "-" if options.get("left_justified") and self.known(
                self.expr(options["left_justified"], ctx), ctx, node, "leftJustified") else ""
            width = "" if width is None else str(self.known(self.expr(width, ctx), ctx, node,
                                                            "minimumLength"))
            if digits is not None:
                digits = self.known(self.expr(digits, ctx), ctx, node, "significantDigits")
        except ModelError:
            return None
        kind_of = self.local_type(value, ctx)
        if kind_of == ir.BOOLEAN:
            return ((value, f"%{flags}{width}s"),)
        if kind_of == ir.INTEGER:
            return ((value, f"%{flags}{width}d"),)
        return ((value, f"%{flags}{width}.{6 if digits is None else digits}g"),)

    def local_type(self, value, ctx) -> str:
        """The type of a scalar expression in a function: Boolean for a relation or a logical
        operation, a local's or input's declared type, else that of a model variable or
        constant (type_of), else Real."""
        if isinstance(value, ir.Relation) or isinstance(value, ir.Op) and value.op in (
                "and", "or", "not"):
            return ir.BOOLEAN
        if isinstance(value, ir.Local):
            for a in ctx.function.inputs + ctx.function.outputs + ctx.function.locals:
                if a.name == value.name:
                    return a.type
        return self.type_of(value)

    def checks(self, section: dict, initial: bool) -> list:
        """The assertions an algorithm section that assigns no variable stands for: each
        statement a call of a function without outputs (`isValidTable(table)` of
        Blocks.Sources.BooleanTable), whose asserts (in the call, with their messages) fail the
        evaluation; checked where the model is evaluated, or in the initialization only for an
        initial algorithm."""
        where = self.sources.location(section.get("span"))
        ctx = Context(where=where, no_event=True)
        result = []
        for statement in section["statements"]:
            kind, body = tag(statement)
            name = body.get("comp", {}).get("name") if kind == "FunctionCall" else None
            fn = self.flat.get("functions", {}).get(name) if name else None
            if fn is None or fn["outputs"] or fn.get("external"):
                self.unsupported("an algorithm section that assigns no variable, other than "
                                 "calls of functions without outputs", ctx, statement)
            if self.asserts_only(name):
                self.unsupported(f"call of {name} in an algorithm section that assigns no "
                                 "variable", ctx, statement)
            called, args = self.call_arguments({"name": body["comp"], "args": body["args"]},
                                               ctx, statement)
            result.append(ir.Assertion(ir.FunctionCall(called.name, args, 0),
                                       f"the checks of {name} failed", False, initial,
                                       self.sources.location(first_span(statement)) or where))
        return result

    def asserts_only(self, name: str) -> bool:
        """Whether the model's function `name` has no outputs and a body of assertions only
        (Modelica.Utilities.Streams.error: `assert(false, string)`)."""
        fn = self.flat.get("functions", {}).get(name)
        return bool(fn) and not fn["outputs"] and not fn.get("locals") and not fn.get(
            "external") and all(tag(statement)[0] == "Assert" for statement in fn["body"])

    def inlined_assertions(self, call: dict, ctx, node) -> list:
        """A call statement of a function that asserts only (asserts_only): its assertions in
        place, each message that is one of its String inputs the call's argument, their
        location the call's.  A condition that reads a variable, or a message built from an
        input, is refused (the assertion is translated where it is called, so a name in it
        would be the caller's)."""
        name = call["comp"]["name"]
        fn = self.flat["functions"][name]
        inputs = [a["name"] for a in fn["inputs"]]
        self.check_argument_count(name, len(call["args"]), len(inputs), ctx, node)
        arguments = dict(zip(inputs, call["args"]))
        statements = []
        for statement in fn["body"]:
            _, body = tag(statement)
            if _reads_any(body["condition"]) or (
                    body.get("level") is not None and _reads_any(body["level"], inputs)):
                self.unsupported(f"call of {name}, whose assert() condition or level reads a variable",
                                 ctx, node)
            kind, message = tag(body["message"])
            if kind == "VarRef" and message["name"]["name"] in arguments:
                message = arguments[message["name"]["name"]]
            elif _reads_any(body["message"]):
                self.unsupported(f"call of {name}, whose assert() message is built from "
                                 "variables", ctx, node)
            else:
                message = body["message"]
            statements.append(self.function_assertion(
                dict(body, message=message), ctx, node,
                call["comp"].get("component_ref", {}).get("span")))
        return statements

    def array_assignment(self, name: str, value, arrays_of: dict, ctx, node, first=None,
                         count=None) -> ir.Statement:
        """`y := e` of a whole vector y in a function: the loop `for i in 1:n loop y[i] :=
        e[i]`, e[i] being e with each vector in it subscripted (MLS 10.6: an element-wise
        expression; a product or quotient of two arrays is not one).  n is the largest of the
        sizes of y and of the vectors in e, so that where they differ a subscript is out of
        range and the call fails, instead of a part of the longer one being dropped.  With
        `first` and `count` (Integer expressions), the slice `y[first:first + count - 1] := e`
        instead: y[first + i - 1] := e[i], n the largest of count and the vectors' sizes."""
        if arrays_of[name] != 1 or any(arrays_of.get(n.name, 1) != 1 for n in ir.walk(value)
                                       if isinstance(n, ir.Local)):
            self.unsupported(f"assignment of a whole array of more than one dimension to {name} "
                             "in a function (assign its elements in loops)", ctx, node)
        index = _loop_index(name, ctx)
        at = ir.Local(index)
        vectors = []

        def element(e):
            if isinstance(e, ir.Local) and e.name in arrays_of:
                vectors.append(e.name)
                return ir.LocalElement(e.name, (at,))
            if isinstance(e, ir.Op):
                args = tuple(element(a) for a in e.args)
                if e.op in ("*", "/") and sum(at in ir.walk(a) for a in args) > 1:
                    self.unsupported(f"the product or quotient of two arrays assigned to {name} in "
                                     "a function (a matrix product, not element-wise)", ctx, node)
                return ir.Op(e.op, args)
            if isinstance(e, ir.Call):
                return ir.Call(e.name, tuple(element(a) for a in e.args))
            if any(isinstance(n, ir.Local) and n.name in arrays_of for n in ir.walk(e)):
                self.unsupported(f"a whole array inside {type(e).__name__} assigned to {name} "
                                 "in a function", ctx, node)
            return e
        elementwise = element(value)
        n = ir.Size(name, 1) if count is None else count
        for vector in dict.fromkeys(vectors):
            n = ir.Call("max", (n, ir.Size(vector, 1)))
        # in a slice, an element past its end is the subscript 0, out of range: a vector longer
        # than the slice fails the call instead of writing past the slice
        target = at if first is None else ir.If(
            ((ir.Relation("<=", at, count), ir.Op("-", (ir.Op("+", (first, at)), ir.Const(1, ir.INTEGER)))),),
            ir.Const(0, ir.INTEGER))
        return ir.Statement("for", index, (ir.Const(1, ir.INTEGER), ir.Const(1, ir.INTEGER), n),
                            body=[ir.Statement("assign", ir.LocalElement(name, (target,)), elementwise)])

    def slice_assignment(self, name: str, bounds: dict, value_node, arrays_of: dict, ctx,
                         node) -> list:
        """The statements of `y[a:b] := e` for a vector y in a function (`state[1:2] := aux` in
        the MSL's random number generators), a to b by step 1: array_assignment on the slice,
        or for an array constructor {e1, ..., en} its elements one by one (a and b known)."""
        if bounds.get("step") is not None:
            self.unsupported(f"a slice of {name} with a step, assigned in a function (assign its "
                             "elements in a loop)", ctx, node)
        first, last = self.expr(bounds["start"], ctx), self.expr(bounds["end"], ctx)
        count = ir.Op("+", (ir.Op("-", (last, first)), ir.Const(1, ir.INTEGER)))
        kind, body = tag(value_node)
        if kind == "Array":   # {e1, ..., en}: the slice's n elements, its bounds known
            elements = [self.expr(e, ctx) for e in body["elements"]]
            size = fold(count)
            if not isinstance(size, ir.Const) or size.value != len(elements):
                self.unsupported(f"{len(elements)} elements assigned to a slice of {name} whose "
                                 "size is not that number at translation", ctx, node)
            return [ir.Statement("assign", ir.LocalElement(
                name, (fold(ir.Op("+", (first, ir.Const(k, ir.INTEGER)))),)), e)
                for k, e in enumerate(elements)]
        return [self.array_assignment(name, self.expr(value_node, ctx), arrays_of, ctx, node,
                                      first, count)]

    def filled_vector(self, name: str, call: dict, arrays_of: dict, ctx, node) -> list:
        """`y := fill(s, n)` (zeros(n), ones(n)) of a whole vector y in a function: the loop
        `for i in 1:n loop y[i] := s`.  That n is y's size (MLS 10.6) rumoca has proven: it
        refuses a fill of another size than its target in every specialisation of the
        function."""
        fname, args = call["function"], call["args"]
        dims = args[1:] if fname == "Fill" else args
        if arrays_of[name] != 1 or len(dims) != 1:
            self.unsupported(f"{fname.lower()}() of more than one dimension assigned to {name} "
                             "in a function (assign its elements in loops)", ctx, node)
        filler = {"Zeros": ir.Const(0, ir.INTEGER), "Ones": ir.Const(1, ir.INTEGER)}.get(fname)
        if filler is None:
            filler = self.expr(args[0], ctx)
            if _whole_arrays(filler, arrays_of):
                self.unsupported(f"fill() of an array assigned to {name} in a function", ctx, node)
        index = _loop_index(name, ctx)
        return [ir.Statement("for", index, (ir.Const(1, ir.INTEGER), ir.Const(1, ir.INTEGER),
                                            self.expr(dims[0], ctx)),
                             body=[ir.Statement("assign", ir.LocalElement(name, (ir.Local(index),)),
                                                filler)])]

    def when_statement(self, body, ctx, node) -> ir.Statement:
        """A when-statement of an algorithm section: ((conditions, statements), ...) for its
        when and elsewhen branches, each condition with its number among the algorithm
        sections' when-conditions (whose values the function stores, so that the runtime
        sees their edges as those of when-equations)."""
        branches = []
        for block in body["blocks"]:
            kind, cond = tag(block["cond"])
            conditions = []
            for element in cond["elements"] if kind == "Array" else [block["cond"]]:
                value = self.value(element, ctx)
                # a vector condition (`when pre_reset then` of a Boolean array) is its elements
                for item in value.items if isinstance(value, arrays.Array) else [value]:
                    if self.reads_initial(item):
                        self.initial_algorithm_conditions.add(self.n_algorithm_conditions)
                    conditions.append((self.n_algorithm_conditions, item))
                    self.n_algorithm_conditions += 1
            statements = self.statements(block["stmts"], ctx.but(top=None))
            branches.append((tuple(conditions), statements))
        return ir.Statement("when", branches=branches)

    def reads_initial(self, e) -> bool:
        """Whether e reads initial(), also through the locals of an algorithm's function."""
        return any(isinstance(n, ir.Phase) and n.name == "initial" or (
            isinstance(n, ir.Local) and n.name in self._local_sources
            and self.reads_initial(self._local_sources[n.name])) for n in ir.walk(e))

    def algorithm_target(self, comp, ctx, node):
        """The output local an algorithm's assignment writes."""
        parts = []
        for part in comp["parts"]:
            subs = [self.model_subscript(s, ctx.but(function=None, algorithm=None), node)
                    for s in part["subs"]]
            if any(not isinstance(x, int) for x in subs):
                self.unsupported("an assignment in an algorithm to an element whose subscript "
                                 "is not a constant", ctx, node)
            parts.append(part["ident"] + (f"[{','.join(map(str, subs))}]" if subs else ""))
        name = ".".join(parts)
        if name not in ctx.algorithm.outputs and name in self.arrays and name not in self.variables:
            shape, elements = self.arrays[name]   # the whole array: its elements' locals
            if all(e in ctx.algorithm.outputs for e in elements):
                return arrays.Array(shape, tuple(ir.Local(ctx.algorithm.outputs[e])
                                                 for e in elements))
        if name not in ctx.algorithm.outputs:
            self.fail(f"the algorithm assigns {name}, which rumoca did not list as its output",
                      ctx, node)
        return ir.Local(ctx.algorithm.outputs[name])


def _size_of_inputs(e, inputs: list) -> bool:
    """Whether the size expression e (of a function's output) is made of constants, scalar
    Integer inputs and size() of array inputs only: a caller knows its value from its
    arguments (their shapes, and the values of those Integer arguments, which must then be
    known at translation)."""
    dims = {i.name: i.ndims for i in inputs}
    integers = {i.name for i in inputs if i.type == ir.INTEGER and not i.ndims}
    return e is not None and all(
        isinstance(n, (ir.Const, ir.Op)) or isinstance(n, ir.Local) and n.name in integers
        or isinstance(n, ir.Call) and n.name in _INTEGER_ARITHMETIC
        or isinstance(n, ir.Size) and 1 <= n.dim <= dims.get(n.name, 0) for n in ir.walk(e))


# What a size expression may call besides + - * / (Filter.base.Bessel: cr[mod(order, 2)],
# c0[integer(order/2)]).
_INTEGER_ARITHMETIC = {"mod", "div", "rem", "integer", "min", "max", "abs", "floor", "ceil"}


def _loop_index(name: str, ctx) -> str:
    """The local loop index of the loops that assign the vector `name` element by element in
    the function being translated, declared once."""
    index = f"{name}.index"   # not a Modelica identifier: no clash with the function's names
    if not any(a.name == index for a in ctx.function.locals):
        ctx.function.locals.append(ir.FunctionArg(index, ir.INTEGER, 0))
    return index


def _range_subscript(subs: list):
    """The range of a target's only subscript `y[a:b]` (rumoca's Range node: start, step,
    end), or None."""
    if len(subs) != 1:
        return None
    kind, body = tag(subs[0])
    if kind != "Expr":
        return None
    inner, bounds = tag(body["expr"])
    return bounds if inner == "Range" else None


def _whole_arrays(e, arrays_of: dict) -> list:
    """The array locals that e uses whole outside a call's arguments (where they are passed as
    arrays): in a scalar expression they have no value."""
    if isinstance(e, ir.FunctionCall):
        return []
    if isinstance(e, ir.Local):
        return [e.name] if e.name in arrays_of else []
    return [name for c in ir.children(e) for name in _whole_arrays(c, arrays_of)]


def _reads_any(node, names=None) -> bool:
    """Whether the expression node refers to any of the names (None: to any variable)."""
    if isinstance(node, dict):
        ref = node.get("VarRef")
        if ref is not None and (names is None or ref["name"]["name"] in names):
            return True
        return any(_reads_any(v, names) for v in node.values())
    if isinstance(node, list):
        return any(_reads_any(v, names) for v in node)
    return False

def _assigns_model_variable(comp: dict, ctx) -> bool:
    """Whether the target `comp` of an assignment in ctx is a variable of the model (in a
    model's algorithm section, a name that is no local of its function)."""
    return ctx.algorithm is not None and comp["parts"][0]["ident"] not in {
        a.name for a in ctx.function.locals}


def _scopes(type_name: str, function: str):
    """The full names a class that a function names type_name may have, innermost first
    (Modelica's lookup from the function's scope outwards)."""
    parts = function.split(".")
    for k in range(len(parts), -1, -1):
        yield ".".join(parts[:k] + [type_name])
