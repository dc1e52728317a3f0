"""Where C is printed: the generated model.c of an FMU.

The generated file holds only what is particular to the model - variable macros, the
Modelica functions, the sorted equations and the residuals of nonlinear blocks - and fills in
the ModelDefinition of runtime/model.h.  The FMI API, integrators and Newton solver are in the
shared runtime.
"""
from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass

from .. import ir
from ..analysis import differentiate
from ..analysis.linear_blocks import derivative_of
from ..analysis.solve import Assignment, MixedBlock, NonlinearBlock, leaves
from ..analysis.structure import Role, derivative_name
from ..errors import ModelError

_C_MATH = {"abs": "fabs", "sqrt": "sqrt", "sin": "sin", "cos": "cos", "tan": "tan",
           "asin": "asin", "acos": "acos", "atan": "atan", "atan2": "atan2", "sinh": "sinh",
           "cosh": "cosh", "tanh": "tanh", "exp": "exp", "log": "log", "log10": "log10",
           "min": "fmin", "max": "fmax", "floor": "floor", "ceil": "ceil", "sign": "real_sign",
           "div": "real_div", "mod": "real_mod", "rem": "real_rem"}
_C_INT_MATH = {"abs": "int_abs", "min": "int_min", "max": "int_max", "sign": "int_sign",
               "div": "int_div", "mod": "int_mod", "rem": "int_rem"}
_C_RELATION = {"<": "lt", "<=": "le", ">": "gt", ">=": "ge"}
# A mixed block whose Reals decide more Booleans than this is not searched (2^n combinations).
MIXED_SEARCH_LIMIT = 10
_ARRAY = {ir.REAL: "r", ir.INTEGER: "i", ir.BOOLEAN: "b", ir.OBJECT: "objects"}
_C_TYPE = {ir.REAL: "double", ir.INTEGER: "int", ir.BOOLEAN: "int", ir.STRING: "const char *",
           ir.OBJECT: "void *"}

HELPERS = r"""
/* Integer and sign helpers: Modelica semantics, and no trap on a zero divisor. */
static inline int int_abs(int a) { return a < 0 ? -a : a; }
static inline int int_min(int a, int b) { return a < b ? a : b; }
static inline int int_max(int a, int b) { return a > b ? a : b; }
static inline int int_sign(int a) { return (a > 0) - (a < 0); }
static inline int int_div(int a, int b) { return b == 0 ? 0 : a / b; }
static inline int int_rem(int a, int b) { return b == 0 ? 0 : a % b; }
static inline int int_mod(int a, int b) { return b == 0 ? 0 : a - (int)floor((double)a / b) * b; }
static inline double square(double a) { return a * a; }
static inline double real_sign(double a) { return (double)((a > 0) - (a < 0)); }
static inline double real_div(double a, double b) { return trunc(a / b); }
static inline double real_mod(double a, double b) { return a - floor(a / b) * b; }
static inline double real_rem(double a, double b) { return a - trunc(a / b) * b; }
/* 0-based offset of a 1-based subscript, clamped into the array so that a bad subscript can
 * never read outside it; *bad records it for the caller to report. */
static inline size_t subscript(int index, size_t size, int *bad) {
    if (index < 1 || (size_t)index > size) { *bad = 1; return index < 1 ? 0 : size - 1; }
    return (size_t)(index - 1);
}
"""


def c_identifier(name: str) -> str:
    """A C identifier for a Modelica name: 'body.v' -> 'body_v', 'der(x)' -> 'der_x',
    'k[1,2]' -> 'k_1_2'."""
    text = re.sub(r"[^0-9A-Za-z_]+", "_", name).strip("_")
    return text or "_"


class CNames:
    """Distinct C identifiers for distinct names.  c_identifier() alone is readable but not
    injective ('A.B_C' and 'A_B.C' both give A_B_C); the registry gives each key the readable
    form the first time it is asked for, with a suffix _2, _3 ... if another key has it."""

    def __init__(self):
        self._given = {}
        self._taken = set()

    def __call__(self, key, text: str) -> str:
        """The identifier of `key` (any hashable), made from `text` when it is new."""
        if key not in self._given:
            name, k = text, 1
            while name in self._taken:
                k += 1
                name = f"{text}_{k}"
            self._taken.add(name)
            self._given[key] = name
        return self._given[key]


def c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def _printf_argument(value: str, conversion: str) -> str:
    """The argument of a printf conversion of a message (%d, %g or %s of a Boolean), cast to
    the type the conversion reads."""
    if conversion.endswith("d"):
        return f", (int)({value})"
    if conversion.endswith("s"):
        return f", ({value}) ? \"true\" : \"false\""
    return f", (double)({value})"


def c_comment(text: str) -> str:
    return text.replace("*/", "* /").replace("\n", " ")


@dataclass
class VariableSlot:
    name: str
    type: str
    vr: int
    kind: str            # model.h kind character
    macro: str


class CModel:
    """Prints model.c for one model.

    slots: name -> VariableSlot for every variable including derivatives and the solver
    parameters; arrays: array name -> (shape, element names)."""

    def __init__(self, model: ir.FlatModel, slots: dict, arrays: dict):
        self.model = model
        self.slots = slots
        self.arrays = arrays
        self.used_functions: list = []
        self.c_sources: list = []   # the C files of the external functions it calls
        self._function_names = CNames()
        self._local_names = CNames()     # of the function being printed
        self._labels = CNames()          # goto labels, unique in model.c
        self.used_accessors: list = []   # (function name, output, element) read one by one

    # ---- types ----
    def _label(self, text: str) -> str:
        """A C label made from text, not given before."""
        return self._labels(object(), text)

    def type_of(self, e, local_types=None) -> str:
        if isinstance(e, ir.Const):
            return e.type
        if isinstance(e, ir.Ref):
            return ir.REAL if e.name == "time" else self.slots[e.name].type
        if isinstance(e, ir.Der):
            return ir.REAL
        if isinstance(e, ir.Pre):
            return self.slots[e.name].type
        if isinstance(e, ir.Element):
            return self.slots[self.arrays[e.base][1][0]].type
        if isinstance(e, (ir.Local, ir.LocalElement)):
            return local_types[e.name].type
        if isinstance(e, ir.Size):
            return ir.INTEGER
        if isinstance(e, (ir.Relation, ir.Sample, ir.Phase)):
            return ir.BOOLEAN
        if isinstance(e, (ir.Delay, ir.DelayDerivative)):
            return ir.REAL
        if isinstance(e, ir.Op):
            if e.op in ("and", "or", "not"):
                return ir.BOOLEAN
            if e.op in ("/", "^"):
                return ir.REAL
            types = {self.type_of(a, local_types) for a in e.args}
            return ir.INTEGER if types <= {ir.INTEGER, ir.BOOLEAN} else ir.REAL
        if isinstance(e, ir.Call):
            if e.name == "integer":
                return ir.INTEGER
            if e.name in _C_INT_MATH and all(self.type_of(a, local_types) == ir.INTEGER
                                             for a in e.args):
                return ir.INTEGER
            return ir.REAL
        if isinstance(e, ir.FunctionCall):
            return self.model.functions[e.name].outputs[e.output].type
        if isinstance(e, ir.If):
            types = {self.type_of(v, local_types) for _, v in e.branches}
            types.add(self.type_of(e.otherwise, local_types))
            if types == {ir.BOOLEAN}:
                return ir.BOOLEAN
            return ir.INTEGER if types <= {ir.INTEGER} else ir.REAL
        raise TypeError(f"no type for {e!r}")

    # ---- expressions ----
    def var(self, name: str) -> str:
        return "m->time" if name == "time" else self.slots[name].macro

    def function_name(self, name: str) -> str:
        if name not in self.used_functions:
            self.used_functions.append(name)
        return self._function_names(name, "fn_" + c_identifier(name))

    def local(self, name: str) -> str:
        """C name of an input, output or local of the function being printed."""
        return self._local_names(name, "L_" + c_identifier(name))

    def size(self, name: str, dim: int) -> str:
        """C name of the size of dimension dim (1-based) of an array of that function."""
        return self._local_names((name, dim), f"{self.local(name)}_n{dim}")

    def expr(self, e, local_types=None) -> str:
        """C text of an expression (model context if local_types is None)."""
        x = lambda sub: self.expr(sub, local_types)  # noqa: E731
        if isinstance(e, ir.Const):
            if e.type == ir.BOOLEAN:
                return "1" if e.value else "0"
            if e.type == ir.STRING:
                return c_string(e.value)
            if e.type == ir.INTEGER:
                return str(int(e.value))
            value = float(e.value)
            if value != value:
                return "NAN"
            if value in (float("inf"), float("-inf")):
                return "INFINITY" if value > 0 else "(-INFINITY)"
            text = repr(value)
            return f"({text})" if value < 0 else text
        if isinstance(e, ir.Ref):
            return self.var(e.name)
        if isinstance(e, ir.Der):
            return self.slots[derivative_name(e.name)].macro
        if isinstance(e, ir.Pre):
            slot = self.slots[e.name]
            which = "before" if e.edge and slot.kind == Role.DISCRETE else "pre"
            return f"m->{which}_{_ARRAY[slot.type]}[{slot.vr}]"
        if isinstance(e, ir.Local):
            return self.local(e.name)
        if isinstance(e, ir.LocalElement):
            return self.local_element(e, local_types)
        if isinstance(e, ir.Size):
            return f"(int){self.size(e.name, e.dim)}"
        if isinstance(e, ir.Element):
            return self.element(e)
        if isinstance(e, ir.Op):
            if e.op == "neg":
                return f"(-{x(e.args[0])})"
            if e.op == "not":
                return f"(!{x(e.args[0])})"
            a, b = e.args
            if e.op == "and":
                return f"({x(a)} && {x(b)})"
            if e.op == "or":
                return f"({x(a)} || {x(b)})"
            if e.op == "^":
                if isinstance(b, ir.Const) and b.value == 2:
                    return f"square({x(a)})"
                return f"pow({x(a)}, {x(b)})"
            if e.op == "/":
                if self.type_of(a, local_types) != ir.REAL and self.type_of(b, local_types) != ir.REAL:
                    return f"((double){x(a)} / {x(b)})"
                return f"({x(a)} / {x(b)})"
            return f"({x(a)} {e.op} {x(b)})"
        if isinstance(e, ir.Relation):
            if e.time_event is not None:   # time (lhs) against a discrete-time threshold
                return f"time_{_C_RELATION[e.op]}(m, {e.time_event}, {x(e.lhs)}, {x(e.rhs)})"
            if e.piece is not None and e.event is not None:   # a loop's (loop_relations.py)
                return (f"loop_{_C_RELATION[e.op]}(m, {e.piece}, {e.event}, {x(e.lhs)}, "
                        f"{x(e.rhs)})")
            if e.event is not None:
                return f"rel_{_C_RELATION[e.op]}(m, {e.event}, {x(e.lhs)}, {x(e.rhs)})"
            op = {"==": "==", "<>": "!="}.get(e.op, e.op)
            if e.piece is not None:
                return f"block_relation(m, {e.piece}, {x(e.lhs)} {op} {x(e.rhs)})"
            return f"({x(e.lhs)} {op} {x(e.rhs)})"
        if isinstance(e, ir.Sample):
            return f"sample_tick(m, {e.index}, {x(e.start)}, {x(e.interval)})"
        if isinstance(e, ir.Delay):
            return (f"delayed(m, {e.index}, {x(e.value)}, {x(e.delay_time)}, "
                    f"{x(e.delay_max)})")
        if isinstance(e, ir.DelayDerivative):
            return (f"delayed_derivative(m, {e.index}, {x(e.value)}, {x(e.delay_time)}, "
                    f"{x(e.delay_max)}, {x(e.d_value)}, {x(e.d_delay_time)}, {x(e.d_time)})")
        if isinstance(e, ir.Phase):
            return f"m->is_{e.name}"
        if isinstance(e, ir.Call):
            args = ", ".join(x(a) for a in e.args)
            if e.name == "integer":
                return f"((int)floor({args}))"
            if self.type_of(e, local_types) == ir.INTEGER:
                return f"{_C_INT_MATH[e.name]}({args})"
            return f"{_C_MATH[e.name]}({args})"
        if isinstance(e, ir.FunctionCall):
            fn = self.model.functions[e.name]
            # where the function reports a bad subscript: the caller's flag
            args = ["bad" if local_types is not None else "&bad_subscript"]
            for a, formal in zip(e.args, fn.inputs):
                args.extend(self.argument(a, formal, local_types))
            if e.output == 0 and not fn.outputs[0].ndims:
                # the value it returns; the other outputs are not wanted
                args += ["NULL"] * (len(fn.outputs) - 1)
                return f"{self.function_name(e.name)}({', '.join(['m'] + args)})"
            key = (e.name, e.output, e.index)
            if key not in self.used_accessors:
                self.used_accessors.append(key)
            return f"{self.accessor_name(*key)}({', '.join(['m'] + args)})"
        if isinstance(e, ir.If):
            text = x(e.otherwise)
            for c, v in reversed(e.branches):
                text = f"({x(c)} ? {x(v)} : {text})"
            return text
        raise ModelError(f"cannot print {type(e).__name__} as C")

    def element(self, e: ir.Element) -> str:
        shape, names = self.arrays[e.base]
        first = self.slots[names[0]]
        offset = " + ".join(
            f"subscript({self.expr(s)}, {n}, &bad_subscript) * {stride}" if stride != 1
            else f"subscript({self.expr(s)}, {n}, &bad_subscript)"
            for s, n, stride in zip(e.subscripts, shape, _strides(shape)))
        return f"m->{_ARRAY[first.type]}[{first.vr} + {offset}]"

    def local_element(self, e: ir.LocalElement, local_types) -> str:
        base, n1 = self.local(e.name), self.size(e.name, 1)
        if len(e.subscripts) == 1:
            return f"{base}[subscript({self.expr(e.subscripts[0], local_types)}, {n1}, bad)]"
        i, j = (self.expr(s, local_types) for s in e.subscripts)
        n2 = self.size(e.name, 2)
        return f"{base}[subscript({i}, {n1}, bad) * {n2} + subscript({j}, {n2}, bad)]"

    def argument(self, a, formal: ir.FunctionArg, local_types) -> list:
        """C arguments for one actual argument: a value, or a pointer and its sizes."""
        if not formal.ndims:
            return [self.expr(a, local_types)]
        ctype = _C_TYPE[formal.type]
        if 0 in a.shape:     # no elements (e.g. the real poles of an even-order filter)
            pointer = f"(const {ctype} *)0"
        elif a.base is None:   # array literal
            values = ", ".join(self.expr(v, local_types) for v in a.elements)
            pointer = f"(const {ctype}[]){{{values}}}"
        elif local_types is not None:   # an array argument of the calling function
            return [self.local(a.base)] + [self.size(a.base, k + 1) for k in range(formal.ndims)]
        else:
            shape, names = self.arrays[a.base]
            first = self.slots[names[0]]
            if self.slots[names[0]].type != formal.type:
                raise ModelError(f"array {a.base} passed as {formal.type} argument {formal.name}")
            offset = ""
            if a.row is not None:
                offset = f" + subscript({self.expr(a.row)}, {shape[0]}, &bad_subscript) * {shape[1]}"
            pointer = f"&m->{_ARRAY[first.type]}[{first.vr}{offset}]"
        sizes = [str(n) for n in a.shape]
        if len(sizes) != formal.ndims:
            raise ModelError(f"argument {formal.name}: a {len(sizes)}-D array for a "
                             f"{formal.ndims}-D input")
        return [pointer] + [f"(size_t){s}" for s in sizes]

    # ---- functions ----
    def function(self, fn: ir.Function) -> str:
        """The C function of a Modelica function.  It returns its first output if that is a
        scalar; every other output is written through a pointer parameter `<name>_out`
        (skipped when NULL)."""
        if fn.external is not None:
            return self.external_function(fn)
        local_types = {a.name: a for a in fn.inputs + fn.outputs + fn.locals}
        self._local_names = CNames()
        self._function_name = fn.name
        returned = fn.outputs[0] if not fn.outputs[0].ndims else None
        written = [a for a in fn.outputs if a is not returned]
        params = self.parameters(fn) + [f"{_C_TYPE[a.type]} *{self.out_pointer(a.name)}"
                                        for a in written]
        result_type = _C_TYPE[returned.type] if returned is not None else "void"
        lines = [f"/* function {fn.name} ({fn.location}) */",
                 f"static {result_type} {self.function_name(fn.name)}({', '.join(params)}) {{",
                 "    int bad_subscript = 0, *bad = &bad_subscript;"]
        declared = {a.name for a in fn.inputs}
        for a in fn.outputs + fn.locals:
            if a.name in declared:
                continue
            declared.add(a.name)
            base = self.local(a.name)
            if a.ndims:
                dims = []
                for k, s in enumerate(a.shape):
                    if s is None:
                        raise ModelError(f"{fn.location}: local array {a.name} of {fn.name} needs a size")
                    dims.append(self.size(a.name, k + 1))
                    lines.append(f"    const size_t {dims[-1]} = (size_t)({self.expr(s, local_types)});")
                size = " * ".join(dims)   # (an array of no elements: C has none, one is made)
                lines.append(f"    {_C_TYPE[a.type]} {base}[{size} > 0 ? {size} : 1];")
                lines.append(f"    for (size_t k = 0; k < {' * '.join(dims)}; k++) {base}[k] = 0;")
            else:
                lines.append(f"    {_C_TYPE[a.type]} {base} = 0;")
        body = self.statements(fn.body, local_types, "    ")
        lines += body
        if any("goto done;" in line for line in body):
            lines.append("done:")
        for a in written:
            base, pointer = self.local(a.name), self.out_pointer(a.name)
            if a.ndims:
                size = " * ".join(self.size(a.name, k + 1) for k in range(a.ndims))
                lines.append(f"    if ({pointer}) for (size_t k = 0; k < {size}; k++) "
                             f"{pointer}[k] = {base}[k];")
            else:
                lines.append(f"    if ({pointer}) *{pointer} = {base};")
        # the caller's evaluation fails too (its _subscript_check), as in an equation
        lines += ["    (void)bad;",
                  "    if (bad_subscript == 1)",
                  "        model_log_error(m, \"function %s: a subscript is out of range at "
                  f"t = %.17g\", {c_string(fn.name)}, m->time);",
                  "    if (bad_subscript) *bad_in_caller = bad_subscript;"]
        if returned is not None:
            lines.append(f"    return {self.local(returned.name)};")
        lines.append("}")
        return "\n".join(lines)

    def external_function(self, fn: ir.Function) -> str:
        """The C function of an external function (MLS 12.9): the call of its C function
        between external_enter and external_leave, so that a ModelicaError in it returns here
        and fails the caller's evaluation (flag 2, logged).  A Real, Integer, Boolean or
        enumeration is passed as double or int, a String as const char *, an array as a
        pointer to its first element (sizes as size_t: size()), an output in the argument list
        by its address; an external object that was not made is refused before the call."""
        call = fn.external
        local_types = {a.name: a for a in fn.inputs + fn.outputs}
        self._local_names = CNames()
        self._function_name = fn.name
        returned = fn.outputs[0] if fn.outputs and not fn.outputs[0].ndims else None
        written = [a for a in fn.outputs if a is not returned]
        params = self.parameters(fn) + [f"{_C_TYPE[a.type]} *{self.out_pointer(a.name)}"
                                        for a in written]
        lines = [f"/* external function {fn.name} ({fn.location}): C function {call.c_name} */",
                 f"static {_C_TYPE[returned.type] if returned else 'void'} "
                 f"{self.function_name(fn.name)}({', '.join(params)}) {{"]
        for a in fn.outputs:   # volatile: set after setjmp, read after a longjmp may come
            lines.append(f"    {_C_TYPE[a.type]} volatile {self.local(a.name)} = 0;")
        for a in fn.inputs:
            if a.type == ir.OBJECT:
                lines += [f"    if (!{self.local(a.name)}) {{",
                          f"        model_log_error(m, \"function %s: the external object %s was not "
                          f"made (its constructor failed)\", {c_string(fn.name)}, {c_string(a.name)});",
                          "        *bad_in_caller = 2;",
                          f"        return{' 0' if returned else ''};", "    }"]

        def argument(e):
            if isinstance(e, ir.Local):
                formal = local_types[e.name]
                if formal.ndims:   # an input (array outputs are refused by the translator)
                    return f"({_C_TYPE[formal.type]} *){self.local(e.name)}"
                if formal in fn.outputs:
                    return f"&{self.local(e.name)}_c"
                return self.local(e.name)
            if isinstance(e, ir.Size):
                return self.size(e.name, e.dim)
            return self.expr(e, local_types)
        text = f"{call.c_name}({', '.join(argument(a) for a in call.args)})"
        if call.returns is not None:
            text = f"{self.local(call.returns)}_c = {text}"
        lines += ["    jmp_buf failed;",
                  "    ExternalFrame saved;",
                  "    if (setjmp(failed) == 0) {"]
        lines += [f"        {_C_TYPE[a.type]} {self.local(a.name)}_c = 0;" for a in fn.outputs]
        lines += ["        external_enter(m, &failed, &saved);",
                  f"        {text};",
                  "        external_leave(&saved);"]
        lines += [f"        {self.local(a.name)} = {self.local(a.name)}_c;" for a in fn.outputs]
        lines += [
                  "    } else {   /* ModelicaError: logged */",
                  "        external_leave(&saved);",
                  f"        model_log_error(m, \"function %s failed at t = %.17g\", {c_string(fn.name)}, "
                  "m->time);",
                  "        *bad_in_caller = 2;",
                  "    }"]
        for a in written:
            pointer = self.out_pointer(a.name)
            lines.append(f"    if ({pointer}) *{pointer} = {self.local(a.name)};")
        if returned is not None:
            lines.append(f"    return {self.local(returned.name)};")
        lines.append("}")
        return "\n".join(lines)

    def parameters(self, fn: ir.Function) -> list:
        """The C parameters of a function: the instance, the caller's flag for a subscript out
        of range, the inputs (an array: a pointer and its sizes)."""
        params = ["ModelInstance *m", "int *bad_in_caller"]
        for a in fn.inputs:
            base = self.local(a.name)
            if a.ndims:
                params.append(f"const {_C_TYPE[a.type]} *{base}")
                params += [f"size_t {self.size(a.name, k + 1)}" for k in range(a.ndims)]
            else:
                params.append(f"{_C_TYPE[a.type]} {base}")
        return params

    def out_pointer(self, name: str) -> str:
        """C name of the pointer parameter an output of the function being printed is
        written through."""
        return self._local_names((name, "out"), f"{self.local(name)}_out")

    def accessor_name(self, name: str, output: int, index) -> str:
        return self._function_names(
            ("output", name, output, index),
            f"{self.function_name(name)}_out{output + 1}" + (f"_{index + 1}" if index is not None else ""))

    def accessor(self, name: str, output: int, index) -> str:
        """A C function that calls function `name` and returns one output (or one element of
        an array output), for a call that stands for that output in an expression."""
        fn = self.model.functions[name]
        self._local_names = CNames()
        params = self.parameters(fn)
        args = [p.split()[-1].lstrip("*") for p in params]
        wanted = fn.outputs[output]
        ctype = _C_TYPE[wanted.type]
        inputs = {a.name: a for a in fn.inputs}
        size = "*".join(str(int(n.value)) if isinstance(n, ir.Const)
                        else f"(size_t)({self.expr(n, inputs)})" for n in wanted.shape) or "1"
        pointers = ["out" if a is wanted else "NULL" for a in fn.outputs
                    if a is not fn.outputs[0] or fn.outputs[0].ndims]
        call = f"{self.function_name(name)}({', '.join(args + pointers)})"
        value = f"out[{index}]" if index is not None else "out"
        storage = f"{ctype} out[{size}];" if wanted.ndims else f"{ctype} out = 0;"
        if not wanted.ndims:
            pointers = ["&out" if p == "out" else p for p in pointers]
            call = f"{self.function_name(name)}({', '.join(args + pointers)})"
        return "\n".join([
            f"/* output {wanted.name}{f' element {index + 1}' if index is not None else ''} of {name} */",
            f"static {ctype} {self.accessor_name(name, output, index)}({', '.join(params)}) {{",
            f"    {storage}",
            f"    {'(void)' if not fn.outputs[0].ndims else ''}{call};",
            f"    return {value};", "}"])

    def statements(self, body: list, local_types, indent: str) -> list:
        lines = []
        x = lambda e: self.expr(e, local_types)  # noqa: E731
        for st in body:
            if st.kind == "assign":
                lines.append(f"{indent}{x(st.target)} = {x(st.value)};")
            elif st.kind == "call":   # (a, b) := f(x)
                fn = self.model.functions[st.value.name]
                args = ["bad"]
                for a, formal in zip(st.value.args, fn.inputs):
                    args.extend(self.argument(a, formal, local_types))
                targets = list(st.target) + [None] * (len(fn.outputs) - len(st.target))
                pointers = [("&" if not out.ndims else "") + x(t) if t is not None else "NULL"
                            for t, out in zip(targets, fn.outputs)
                            if out is not fn.outputs[0] or out.ndims]
                call = f"{self.function_name(fn.name)}({', '.join(['m'] + args + pointers)})"
                if not fn.outputs[0].ndims and targets[0] is not None:
                    call = f"{x(targets[0])} = {call}"
                lines.append(f"{indent}{call};")
            elif st.kind == "for":
                lines += self.for_statement(st, local_types, indent)
            elif st.kind == "while":
                lines.append(f"{indent}while ({x(st.value)}) {{")
                lines += self.statements(st.body, local_types, indent + "    ")
                lines.append(f"{indent}}}")
            elif st.kind == "if":
                for k, (cond, stmts) in enumerate(st.branches):
                    lines.append(f"{indent}{'if' if k == 0 else '} else if'} ({x(cond)}) {{")
                    lines += self.statements(stmts, local_types, indent + "    ")
                if st.otherwise:
                    lines.append(f"{indent}}} else {{")
                    lines += self.statements(st.otherwise, local_types, indent + "    ")
                lines.append(f"{indent}}}")
            elif st.kind == "when":   # in an algorithm section's function
                lines += self.when_statement(st, local_types, indent)
            elif st.kind == "assert":   # the call fails: its caller's evaluation too (flag 2)
                parts, where = st.target
                text = "".join(p.replace("%", "%%") if isinstance(p, str) else p[1] for p in parts)
                values = "".join(_printf_argument(x(p[0]), p[1]) for p in parts
                                 if not isinstance(p, str))
                lines += [f"{indent}if (!({x(st.value)})) {{",
                          f"{indent}    model_log_error(m, \"%s: assert failed in function %s at t = "
                          f"%.17g: \" {c_string(text)}, {c_string(where)}, "
                          f"{c_string(self._function_name)}, m->time{values});",
                          f"{indent}    bad_subscript = 2;",
                          f"{indent}    goto done;",
                          f"{indent}}}"]
            elif st.kind == "return":
                lines.append(f"{indent}goto done;")
            elif st.kind == "break":
                lines.append(f"{indent}break;")
        return lines


    def for_statement(self, st: ir.Statement, local_types, indent: str) -> list:
        """A for-statement over start:step:stop: the range evaluated once, before the loop
        (MLS 11.2.2.1), and counted down where the step is negative (a step given as -1 is the
        negation of a literal, which the loop's test took for an upward count: the loop did
        not run)."""
        var = self.local(st.target)
        start, step, stop = st.value
        c_type = _C_TYPE[self.type_of(ir.Local(st.target), local_types)]
        first, by, last = (self._local_names((id(st), part), f"{var}_{part}")
                           for part in ("first", "step", "last"))
        try:   # a step known at translation (0 is tested at run time, below)
            sign = ir.evaluate(step, {}) or None
        except (KeyError, TypeError, ArithmeticError):
            sign = None
        test = (f"{var} <= {last}" if sign is not None and sign > 0 else
                f"{var} >= {last}" if sign is not None and sign < 0 else
                f"({by} > 0 ? {var} <= {last} : {var} >= {last})")
        zero = [] if sign is not None else [
            f"{indent}    if ({by} == 0) {{",
            f"{indent}        model_log_error(m, \"function %s: the range of {c_comment(st.target)} "
            f"has the step 0 at t = %.17g\", {c_string(self._function_name)}, m->time);",
            f"{indent}        bad_subscript = 2;",
            f"{indent}        goto done;",
            f"{indent}    }}"]
        return ([f"{indent}{{   /* for {st.target} in its range, evaluated once */",
                 f"{indent}    const {c_type} {first} = {self.expr(start, local_types)}, "
                 f"{by} = {self.expr(step, local_types)}, {last} = {self.expr(stop, local_types)};"]
                + zero + [f"{indent}    for ({var} = {first}; {test}; {var} += {by}) {{"]
                + self.statements(st.body, local_types, indent + "        ")
                + [f"{indent}    }}", f"{indent}}}"])

    def when_statement(self, st: ir.Statement, local_types, indent: str) -> list:
        """A when-statement: every condition's value is stored first (when_edge, after the
        model's when-conditions), then the first branch with a rising condition runs."""
        base = len(self.model.when_conditions)
        lines, edges = [f"{indent}{{   /* when-statement */"], []
        for conditions, _ in st.branches:
            names = []
            for j, condition in conditions:
                names.append(self._local_names(("when", j), f"edge_{j + 1}"))
                lines.append(f"{indent}    const int {names[-1]} = when_edge(m, {base + j}, "
                             f"{self.expr(condition, local_types)});")
            edges.append(" || ".join(names))
        for k, ((_, statements), edge) in enumerate(zip(st.branches, edges)):
            lines.append(f"{indent}    {'if' if k == 0 else '} else if'} ({edge}) {{")
            lines += self.statements(statements, local_types, indent + "        ")
        return lines + [f"{indent}    }}", f"{indent}}}"]

    # ---- the model's sorted equations ----
    def assignment(self, a: Assignment, indent: str, set_pre=()) -> list:
        lines = [f"{indent}/* {a.equation.location}: {c_comment(a.equation.text)} */",
                 f"{indent}{self.var(a.target)} = {self.expr(a.value)};"]
        if a.target in set_pre:   # a discrete variable given by an initial equation
            slot = self.slots[a.target]
            lines.append(f"{indent}m->pre_{_ARRAY[slot.type]}[{slot.vr}] = {slot.macro};")
        return lines

    def residual_function(self, block: NonlinearBlock) -> str:
        what = (f"linear block {block.index}: residuals affine in" if block.linear is not None
                else f"nonlinear block {block.index}: Newton on")
        lines = [f"/* {what} {', '.join(block.tearing)} */",
                 f"static int residual_{block.index}(ModelInstance *m, const double *x, "
                 "double *res) {",
                 "    int bad_subscript = 0;"]
        for k, name in enumerate(block.tearing):
            lines.append(f"    {self.var(name)} = x[{k}];")
        for a in block.inner:
            lines += self.assignment(a, "    ")
        for k, eq in enumerate(block.residuals):
            lines.append(f"    /* {eq.location}: {c_comment(eq.text)} */")
            lines.append(f"    res[{k}] = {self.expr(eq.residual)};")
        lines.append(_subscript_check("    ", f"{_kind(block)} block {block.index}"))
        lines += ["    return MODEL_OK;", "}"]
        return "\n".join(lines)

    def jacobian_function(self, block: NonlinearBlock) -> str:
        """The C function that writes the Jacobian of a linear block (row major), from the
        derivatives of its inner variables; none of it depends on the block's variables."""
        n, linear = len(block.tearing), block.linear
        names = CNames()
        slots = dict(self.slots)
        for target, k, _ in linear.derivatives:
            name = derivative_of(target, k)
            slots[name] = VariableSlot(name, ir.REAL, -1, Role.LOCAL, names(
                name, f"d_{c_identifier(target)}" + (f"_{k + 1}" if n > 1 else "")))
        printer = copy.copy(self)       # the same C names, and these derivatives as locals
        printer.slots = slots
        used = {node.name for row in linear.rows for d in row for node in ir.walk(d)
                if isinstance(node, ir.Ref)}
        body = []
        for target, k, d in reversed(linear.derivatives):   # only those used, in order
            name = derivative_of(target, k)
            if name in used:
                used |= {node.name for node in ir.walk(d) if isinstance(node, ir.Ref)}
                body.insert(0, f"    const double {slots[name].macro} = {printer.expr(d)};  "
                               f"/* d({c_comment(target)})/d({c_comment(block.tearing[k])}) */")
        body += [f"    jacobian[{i * n + k}] = {printer.expr(d)};"
                 for i, row in enumerate(linear.rows) for k, d in enumerate(row)]
        return "\n".join(
            [f"/* linear block {block.index}: d(residuals)/d({', '.join(block.tearing)}), "
             "free of them */",
             f"static int jacobian_{block.index}(ModelInstance *m, double *jacobian) {{",
             "    int bad_subscript = 0;"] + body +
            [_subscript_check("    ", f"linear block {block.index} (Jacobian)"), "    return MODEL_OK;",
             "}"])

    # ---- directional derivatives ----
    def _directional_printer(self, with_time: bool, computed_parameters=frozenset()):
        """(leaf, printer, continuous): the leaf of differentiate.derivative that gives the directional
        derivative of a variable as dv[its Real value reference] (the time's as dv[n_reals], or zero
        without with_time; zero for parameters other than computed_parameters, constants, discrete
        and non-Real variables: constant between events), a copy of this printer that prints
        those as C, and the names of the variables with derivatives."""
        slots = dict(self.slots)
        variables = self.model.variables
        continuous = {name for name, slot in self.slots.items()
                      if slot.type == ir.REAL and slot.kind in (Role.INPUT, Role.OUTPUT, Role.STATE,
                                                                Role.DERIVATIVE, Role.LOCAL)
                      and (name not in variables or variables[name].variability == "continuous")}
        continuous |= set(computed_parameters)

        def leaf(name):
            if name == "time" and with_time:   # its seed follows the Reals' (model.h: directional)
                if "d#time" not in slots:
                    slots["d#time"] = VariableSlot("d#time", ir.REAL, -1, "l", "dv[MODEL.n_reals]")
                return ir.Ref("d#time")
            if name not in continuous:
                return differentiate.ZERO
            key = "d#" + name
            if key not in slots:
                slots[key] = VariableSlot(key, ir.REAL, -1, Role.LOCAL, f"dv[{self.slots[name].vr}]")
            return ir.Ref(key)
        printer = copy.copy(self)
        printer.slots = slots
        return leaf, printer, continuous

    def directional_function(self, steps: list) -> str:
        """The C function directional(m, dv) that propagates the directional derivatives in
        dv (of the Reals, by value reference; the knowns' set by the caller, the others zero)
        through the evaluation's steps, from the symbolic derivatives of its assignments
        (differentiate.py) and, for a block, the implicit derivative of its residuals: with
        the tearing variables' derivatives t, the residuals' derivatives are A t + b; b at
        t = 0, A's columns at the unit vectors (the derivatives are linear in t, so exactly),
        then A t = -b (solve_directional, LU).  With the time's derivative too (the output
        derivatives' need) where the exporter can form it; else without, and
        self.no_time_derivative says why (None: with it).  Raises
        differentiate.NotDifferentiable where an expression has no derivative with respect to
        the states and inputs either."""
        try:
            text = self._directional_function(steps, with_time=True)
            self.no_time_derivative = None
        except differentiate.NotDifferentiable as exc:
            text = self._directional_function(steps, with_time=False)
            self.no_time_derivative = ("the exporter cannot differentiate the model with respect "
                                       f"to the time: {exc}")
        return text

    def initial_directional_function(self, steps: list) -> str:
        """The C function directional_initial(m, dv): directional_function's over the steps
        of an initialisation that solves a problem of its own (initial equations), which
        computes the initial unknowns from the inputs and the states whose start is given;
        without the time's derivative.  The Real parameters it computes (fixed = false, and
        those bound to them) carry derivatives as the variables do.  Raises
        differentiate.NotDifferentiable where an expression has no derivative."""
        _, _, continuous = self._directional_printer(False)
        computed = set()
        for step in leaves(steps):
            for target in ([step.target] if isinstance(step, Assignment)
                           else step.tearing + [a.target for a in step.inner]):
                slot = self.slots.get(target)
                variable = self.model.variables.get(target)
                if slot is not None and slot.type == ir.REAL and target not in continuous and (
                        variable is None or variable.variability != "discrete"):
                    computed.add(target)
        return self._directional_function(steps, with_time=False, name="directional_initial",
                                          what="of the initialisation",
                                          computed_parameters=computed)

    def _directional_function(self, steps: list, with_time: bool, name: str = "directional",
                              what: str = "of the evaluation", computed_parameters=frozenset()) -> str:
        leaf, printer, continuous = self._directional_printer(with_time, computed_parameters)
        functions, generated = self.model.functions, {}

        def d(e):   # (functions without a derivative get forward-mode ones, in functions)
            return printer.expr(differentiate.derivative(e, leaf, functions, generated))

        def assignments(items, indent):
            lines = []
            for a in items:
                if a.target in continuous and self.slots[a.target].kind != Role.INPUT:
                    lines.append(f"{indent}dv[{self.slots[a.target].vr}] = {d(a.value)};  "
                                 f"/* d({c_comment(a.target)}) */")
            return lines
        helpers, body = [], []
        for step in leaves(steps):   # a mixed block's discretes are constant: no derivative
            if isinstance(step, Assignment):
                body += assignments([step], "    ")
                continue
            n, k = len(step.tearing), step.index
            helpers += [f"/* block {k}: the derivatives of its inner variables and residuals "
                        "from those in dv */",
                        f"static int directional_block_{k}(ModelInstance *m, double *dv, "
                        "double *dres) {", "    int bad_subscript = 0;", "    (void)dv;"]
            helpers += assignments(step.inner, "    ")
            helpers += [f"    dres[{i}] = {d(eq.residual)};" for i, eq in enumerate(step.residuals)]
            helpers += [_subscript_check("    ", f"block {k} (directional derivatives)"),
                        "    return MODEL_OK;", "}", ""]
            tearing = [self.slots[t].vr for t in step.tearing]
            places = sorted({str(eq.location) for eq in step.residuals})
            description = f"{k} ({', '.join(places[:3])}{', ...' if len(places) > 3 else ''})"
            body += [f"    {{   /* block {k}: {c_comment(', '.join(step.tearing))} */",
                     f"        static const fmi2ValueReference tearing[{n}] = "
                     f"{{{', '.join(map(str, tearing))}}};",
                     f"        double a[{n * n}], b[{n}], column[{n}];",
                     f"        for (size_t j = 0; j < {n}; j++) dv[tearing[j]] = 0;",
                     f"        if (directional_block_{k}(m, dv, b) != MODEL_OK) return MODEL_ERROR;",
                     f"        for (size_t c = 0; c < {n}; c++) {{",
                     f"            for (size_t j = 0; j < {n}; j++) dv[tearing[j]] = j == c;",
                     f"            if (directional_block_{k}(m, dv, column) != MODEL_OK) "
                     "return MODEL_ERROR;",
                     f"            for (size_t i = 0; i < {n}; i++) a[i * {n} + c] = column[i] - b[i];",
                     "        }",
                     f"        for (size_t i = 0; i < {n}; i++) b[i] = -b[i];",
                     f"        if (solve_directional(m, {c_string(description)}, {n}, a, b) != "
                     "MODEL_OK) return MODEL_ERROR;",
                     f"        for (size_t j = 0; j < {n}; j++) dv[tearing[j]] = b[j];",
                     f"        if (directional_block_{k}(m, dv, column) != MODEL_OK) "
                     "return MODEL_ERROR;",
                     "    }"]
        return "\n".join(
            helpers + [f"/* directional derivatives {what}: dv by Real value reference */",
                       f"static int {name}(ModelInstance *m, double *dv) {{",
                       "    int bad_subscript = 0;", "    (void)dv;"] + body +
            [_subscript_check("    ", "directional derivatives"), "    return MODEL_OK;", "}", ""])

    def solve_call(self, block: NonlinearBlock, indent: str,
                   on_failure: str = "return MODEL_ERROR;") -> list:
        n = len(block.tearing)
        places = sorted({str(eq.location) for eq in block.residuals + [a.equation for a in block.inner]})
        description = f"{block.index} ({', '.join(places[:3])}{', ...' if len(places) > 3 else ''})"
        nominal = ", ".join(repr(float(self.model.variables[v].nominal or 1.0))
                            if v in self.model.variables else "1.0" for v in block.tearing)
        names = ", ".join(c_string(v) for v in block.tearing)
        guess = ", ".join(self.var(v) for v in block.tearing)
        if block.linear is not None:
            solve = (f"solve_linear(m, {block.slot}, {c_string(description)}, {n}, x, names, "
                     f"residual_{block.index}, jacobian_{block.index})")
        else:
            first, count = block.relations
            solve = (f"solve_nonlinear(m, {c_string(description)}, {n}, x, nominal, names, "
                     f"residual_{block.index}, {first}, {count})")
        return [f"{indent}{{   /* {_kind(block)} block {block.index}: {n} unknown(s), "
                f"{len(block.inner)} computed from them */"] + (
                [] if block.linear is not None else
                [f"{indent}    static const double nominal[{n}] = {{{nominal}}};"]) + [
                f"{indent}    static const char *const names[{n}] = {{{names}}};",
                f"{indent}    double x[{n}] = {{{guess}}};",
                f"{indent}    if ({solve} != MODEL_OK) {on_failure}",
                f"{indent}}}"]

    def steps(self, steps: list, indent: str = "    ", set_pre=(), checks=(),
              on_failure: str = "return MODEL_ERROR;") -> list:
        """C of the steps; set_pre: variables whose pre() is set with them (initialization);
        each of the index reduction's selection checks follows the step that computes the
        last variable it needs; on_failure: the C statement where one fails (a mixed block's
        search goes on to its next combination)."""
        after = {}
        for check in checks:
            needs = {n.name if isinstance(n, ir.Ref) else derivative_name(n.name)
                     for row in check.jacobian for x in row for n in ir.walk(x)
                     if isinstance(n, (ir.Ref, ir.Der))}
            last = max((k for k, step in enumerate(steps) if needs & _targets(step)), default=-1)
            after.setdefault(last, []).append(check)
        lines = []
        for check in after.get(-1, []):
            lines += self.selection_check(check, indent, on_failure)
        for k, step in enumerate(steps):
            if isinstance(step, Assignment):
                lines += self.assignment(step, indent, set_pre)
            elif isinstance(step, MixedBlock):
                lines += self.mixed_block(step, indent, set_pre, on_failure)
            else:
                lines += self.solve_call(step, indent, on_failure)
            for check in after.get(k, []):
                lines += self.selection_check(check, indent, on_failure)
        return lines

    def mixed_block(self, block: MixedBlock, indent: str, set_pre=(),
                    on_failure: str = "return MODEL_ERROR;") -> list:
        """C of a MixedBlock: its Reals with the discretes as they are, then the discretes,
        again while a discrete changes (at most MIXED_ITERATIONS times); where they still
        change, again with one change at a time (below); where that fails too, or the Reals
        cannot be solved, a search over the Booleans the Reals decide (below); then an error
        naming them.  Between events its relations are frozen and one pass is all."""
        names = [a.target for a in block.discretes]
        places = sorted({str(a.equation.location) for a in block.discretes})
        description = f"{block.index} ({', '.join(places[:3])}{', ...' if len(places) > 3 else ''})"
        inner = indent + "        "
        # The discretes of the Reals: the first that changed keeps its new value in a cycle
        # (below); the search sets each combination of them.
        reals = set().union(*map(_targets, block.steps))
        of_reals = [(k, a) for k, a in enumerate(block.discretes)
                    if any(isinstance(n, (ir.Ref, ir.Der)) and
                           (n.name if isinstance(n, ir.Ref) else derivative_name(n.name)) in reals
                           for n in ir.walk(a.value))]
        searched = (0 < len(of_reals) <= MIXED_SEARCH_LIMIT
                    and all(self.slots[a.target].type == ir.BOOLEAN for _, a in of_reals))
        label = self._label(f"mixed_{block.index}_search") if searched else ""
        failed = f"goto {label};" if searched else on_failure

        def sweep(indent, on_failure):
            remember = [f"{indent}was_{k} = {self.var(n)};" for k, n in enumerate(names)]
            changed = " || ".join(f"{self.var(n)} != was_{k}" for k, n in enumerate(names))
            return (self.steps(block.steps, indent, set_pre, on_failure=on_failure) + remember
                    + [line for a in block.discretes for line in self.assignment(a, indent, set_pre)]
                    + [f"{indent}changed = {changed};"])

        # A cycle of the sweep above: every discrete computed from the same Reals, so that
        # one that only follows the others (a clutch's `locked = not (startForward or
        # startBackward ...)`) is never in the Reals' solution with the others as they are
        # then.  So: the first discrete of the Reals that changed keeps its new value, the
        # later ones their old, the ones of discretes alone are computed from those, and the
        # Reals are solved again (a Gauss-Seidel iteration over the discretes).
        first_only = []
        for position, (k, a) in enumerate(of_reals[:-1]):
            back = [f"{self.var(b.target)} = was_{j};" for j, b in of_reals[position + 1:]]
            back += [f"m->pre_{_ARRAY[self.slots[b.target].type]}[{self.slots[b.target].vr}] = "
                     f"{self.slots[b.target].macro};" for _, b in of_reals[position + 1:]
                     if b.target in set_pre]
            first_only.append(f"{inner}{'if' if position == 0 else 'else if'} "
                              f"({self.var(a.target)} != was_{k}) {{ {' '.join(back)} }}")
        decided = {k for k, _ in of_reals}

        def follow(indent):   # the discretes of discretes alone, from those of the Reals
            return [line for k, a in enumerate(block.discretes) if k not in decided
                    for line in self.assignment(a, indent, set_pre)]
        declared = ", ".join(f"was_{k} = {self.var(n)}" for k, n in enumerate(names))
        more = (f" (and {len(names)} times as many, one change at a time)" if len(names) > 1
                else "")
        lines = [f"{indent}{{   /* mixed block {block.index}: {c_comment(', '.join(names))} "
                 "from their equations, the Reals with them as they are; again while they "
                 "change */",
                 f"{indent}    int mixed_iterations = 0, changed{' = 0' if searched else ''}, {declared};"]
        if searched:
            entry = " | ".join(f"({self.var(a.target)} ? {1 << bit}u : 0u)"
                               for bit, (_, a) in enumerate(of_reals))
            lines += [f"{indent}    const unsigned entry = {entry};",
                      f"{indent}    mixed_trials_begin(m);"]
        lines += ([f"{indent}    do {{"] + sweep(inner, failed)
                  + [f"{indent}    }} while (changed && ++mixed_iterations < MIXED_ITERATIONS);"])
        if len(names) > 1:
            lines += ([f"{indent}    if (changed) {{   /* a cycle: one change at a time */",
                       f"{indent}      mixed_iterations = 0;",
                       f"{indent}      do {{"] + first_only + follow(inner) + sweep(inner, failed)
                      + [f"{indent}      }} while (changed && ++mixed_iterations < "
                         f"{len(names)} * MIXED_ITERATIONS);",
                         f"{indent}    }}"])
        if not searched:
            return lines + [
                f"{indent}    if (changed) {{",
                f"{indent}        model_log_error(m, \"mixed block %s: %s still change after "
                f"%d iterations{more} at t = %.17g\", {c_string(description)}, "
                f"{c_string(', '.join(names))}, MIXED_ITERATIONS, m->time);",
                f"{indent}        {on_failure}",
                f"{indent}    }}",
                f"{indent}}}"]
        deep = inner + "        "
        assume = [f"{deep}{self.var(a.target)} = (combination & {1 << bit}u) != 0;"
                  for bit, (_, a) in enumerate(of_reals)]
        assume += [f"{deep}m->pre_b[{self.slots[a.target].vr}] = {self.slots[a.target].macro};"
                   for _, a in of_reals if a.target in set_pre]
        booleans = ", ".join(a.target for _, a in of_reals)
        return (lines + [
            f"{indent}    if (changed) {{",
            f"{indent}    {label}: ;   /* no fixed point from the discretes as they were, or the Reals",
            f"{indent}       * not solvable with them: every combination of {c_comment(booleans)}",
            f"{indent}       * (the Booleans the Reals decide), the fewest changes first, until one",
            f"{indent}       * whose Reals are solvable gives those Booleans again */",
            f"{indent}        int found = 0;",
            f"{indent}        for (unsigned changes = 0; changes <= {len(of_reals)} && !found; changes++) {{",
            f"{indent}          for (unsigned combination = 0; combination < {1 << len(of_reals)}u "
            "&& !found; combination++) {",
            f"{deep}if (mixed_changes(combination, entry) != changes) continue;"]
            + assume + follow(deep) + sweep(deep, f"goto {label}_next;") + [
            f"{deep}found = !changed;",
            f"{indent}          {label}_next: ;",
            f"{indent}          }}",
            f"{indent}        }}",
            f"{indent}        if (!found) {{",
            f"{indent}            mixed_trials_end(m);",
            f"{indent}            mixed_search_failed(m, {c_string(description)}, "
            f"{c_string(booleans)});",
            f"{indent}            {on_failure}",
            f"{indent}        }}",
            f"{indent}    }}",
            f"{indent}    mixed_trials_end(m);",
            f"{indent}}}"])

    def selection_check(self, check, indent: str, on_failure: str = "return MODEL_ERROR;") -> list:
        """C that stops where the index reduction's static choice of dummy derivatives at one
        level (index_reduction.SelectionCheck) is no longer the well-conditioned one."""
        n, columns = len(check.equations), len(check.columns)
        entries = ", ".join(self.expr(x) for row in check.jacobian for x in row)
        names = ", ".join(c_string(v) for v in check.candidates)
        scales = ", ".join(repr(float(x)) for x in check.scales)
        places = ", ".join(sorted({str(eq.location) for eq in check.equations}))
        return [f"{indent}{{   /* index reduction, level {check.level}: the dummy derivatives "
                f"{c_comment(', '.join(check.columns[:n]))} of {c_comment(places)} */",
                f"{indent}    static const char *const candidates[{columns}] = {{{names}}};",
                f"{indent}    static const double scales[{columns}] = {{{scales}}};",
                f"{indent}    const double jacobian[{n * columns}] = {{{entries}}};",
                f"{indent}    double work[{n * n + n}];",
                f"{indent}    int pivots[{n}];",
                f"{indent}    if (check_state_selection(m, {c_string(places)}, {n}, {check.fixed}, "
                f"{columns - n}, "
                f"jacobian, scales, candidates, work, pivots) != MODEL_OK) {on_failure}",
                f"{indent}}}"]

    def start_checks(self, checks, indent: str = "    ") -> list:
        """C that rejects a redundant fixed start value (initialisation.Plan.start_checks: of a
        variable the other initial conditions determine) that they contradict."""
        lines = []
        for name, start, why in checks:
            nominal = repr(float(self.model.variables[name].nominal or 1.0))
            lines.append(f"{indent}if (check_fixed_start(m, {c_string(name)}, {self.var(name)}, "
                         f"{self.expr(start)}, {nominal}, {c_string(why)}) != MODEL_OK) "
                         "return MODEL_ERROR;")
        return lines

    def conditions(self, indent: str = "    ") -> list:
        return [f"{indent}m->cond[{k}] = {self.expr(c)};"
                for k, c in enumerate(self.model.when_conditions)]

    def assertions(self) -> list:
        """The function that checks the model's assert()s (none: no lines); `initializing`:
        also those of the initial equations."""
        if not self.model.assertions:
            return []
        lines = ["", "/* assert(): where a condition is false the evaluation fails (a warning is "
                 "logged, for AssertionLevel.warning) */",
                 "static int assertions(ModelInstance *m, int initializing) {",
                 "    int bad_subscript = 0;", "    (void)initializing;"]
        for k, a in enumerate(self.model.assertions):
            guard = "initializing && " if a.initial else ""
            lines += [f"    /* {a.location}: assert({c_comment(ir.format_expr(a.condition))}) */",
                      f"    if ({guard}!{self.expr(a.condition)} && assertion_failed(m, {k}) != "
                      "MODEL_OK) return MODEL_ERROR;"]
        return lines + [_subscript_check("    ", "assertions"), "    return MODEL_OK;", "}"]

    def when_clauses(self) -> list:
        """The body of fire_when_clauses.  reinit() takes effect after every when-clause has
        fired (its value is computed where it is written, from the values before)."""
        reinits = [a for clause in self.model.when_clauses for _, actions in clause.branches
                   for a in actions if isinstance(a, ir.Reinit)]
        lines = []
        if reinits:
            lines += [f"    double reinit_value[{len(reinits)}];",
                      f"    int reinit_now[{len(reinits)}] = {{0}};"]
        k_reinit = 0
        for clause in self.model.when_clauses:
            lines.append(f"    /* {clause.location}: when */")
            for k, (conds, actions) in enumerate(clause.branches):
                edge = " || ".join(f"(m->cond[{c}] && !m->pre_cond[{c}])" for c in conds)
                lines.append(f"    {'if' if k == 0 else '} else if'} ({edge}) {{")
                for action in actions:
                    if isinstance(action, tuple):
                        lines.append(f"        {self.var(action[0])} = {self.expr(action[1])};")
                        continue
                    indent = "        "
                    if action.condition is not None:
                        lines.append(f"        if ({self.expr(action.condition)}) {{")
                        indent += "    "
                    if isinstance(action, ir.Reinit):
                        lines += [f"{indent}reinit_value[{k_reinit}] = {self.expr(action.value)};  "
                                  f"/* reinit({c_comment(action.state)}) */",
                                  f"{indent}reinit_now[{k_reinit}] = 1;"]
                        k_reinit += 1
                    else:
                        lines.append(f"{indent}request_terminate(m, {action.index});  "
                                     f"/* terminate({c_comment(action.message)}) */")
                    if action.condition is not None:
                        lines.append("        }")
            lines.append("    }")
        for k, action in enumerate(reinits):
            lines.append(f"    if (reinit_now[{k}]) {self.var(action.state)} = reinit_value[{k}];")
        return lines


def _targets(step) -> set:
    """The variables a step computes."""
    if isinstance(step, Assignment):
        return {step.target}
    if isinstance(step, MixedBlock):
        return set().union(*map(_targets, step.steps)) | {a.target for a in step.discretes}
    return set(step.tearing) | {a.target for a in step.inner}


def _kind(block: NonlinearBlock) -> str:
    """How the runtime's messages call a block: linear (solved directly) or nonlinear."""
    return "linear" if block.linear is not None else "nonlinear"


def _mentions_phase(e, name: str) -> bool:
    """Whether expression e reads initial() or terminal() (name)."""
    return any(isinstance(n, ir.Phase) and n.name == name for n in ir.walk(e))


def _model_expressions(model: ir.FlatModel):
    """Every expression of the model's equations, when-clauses and algorithm functions."""
    for eq in model.equations + model.initial_equations:
        yield eq.residual
    yield from model.when_conditions
    for clause in model.when_clauses:
        for _, actions in clause.branches:
            for action in actions:
                if isinstance(action, tuple):
                    yield action[1]
                else:
                    yield from (e for e in (getattr(action, "value", None), action.condition)
                                if e is not None)


def _subscript_check(indent: str, where: str) -> str:
    """The C that fails the evaluation where a subscript was out of range (bad_subscript 1) or
    a function's assert failed (2: the function logged which)."""
    return (f"{indent}if (bad_subscript) {{ model_log_error(m, bad_subscript == 2 ? \"{where}: a "
            f"function's assert failed at t=%g\" : \"{where}: a subscript is out of range at "
            f"t=%g\", m->time); return MODEL_ERROR; }}")


def _c_array(ctype: str, name: str, values: list) -> tuple:
    """A static const array definition and the expression to reference it (NULL if empty)."""
    if not values:
        return "", "NULL"
    body = ",\n    ".join(", ".join(values[k:k + 8]) for k in range(0, len(values), 8))
    return f"static const {ctype} {name}[{len(values)}] = {{\n    {body}\n}};\n", name


@dataclass
class ModelCode:
    """What model.c is printed from besides the CModel: the steps of the evaluation and of the
    initialisation (None where it is the ordinary evaluation), the calculated parameters in
    the order they are computed, the start values given by expressions ((name, expression)),
    the value references of solver.method, solver.step and solver.maxSteps, the states no
    derivative depends on (zero_columns), the index_reduction.Reduction of a model of index > 1
    (its checks are printed into the evaluation and initialisation), whether no derivative
    depends on the time but through the states (autonomous), the directional derivatives
    (the C of CModel.directional_function, or None and why there is none), and the variables a
    value set before the end of the initialisation cannot change (build._overwritten_starts:
    the runtime refuses to set them)."""
    eval_steps: list
    init_steps: list | None
    parameter_order: list
    start_guesses: list
    solver_vrs: tuple
    zero_columns: set
    reduction: object = None
    autonomous: bool = False
    directional: tuple = (None, None)
    overwritten_starts: set = frozenset()
    # CModel.initial_directional_function's C, or None and why not (None: no initialisation
    # of its own)
    initial_directional: tuple = (None, None)
    n_loop_indicators: int = 0   # the last indicators, of the loops' relations (loop_relations.py)


def print_model_c(c: CModel, guid: str, code: ModelCode) -> str:
    """The whole model.c."""
    slots = sorted(c.slots.values(), key=lambda s: (s.type, s.vr))
    checks = code.reduction.selection_checks if code.reduction is not None else ()
    plan = getattr(c, "initialisation", None)
    blocks = [b for b in leaves(code.eval_steps + (code.init_steps or []))
              if isinstance(b, NonlinearBlock)]
    linear = [b for b in blocks if b.linear is not None]
    # What calls Modelica functions is printed first: the functions it used are collected on
    # the way (c.used_functions) and printed before it in the file.
    residuals = [c.residual_function(b) for b in blocks] + [
        c.jacobian_function(b) for b in linear]
    if code.directional[0] is not None:
        residuals.append(code.directional[0])
    if code.initial_directional[0] is not None:
        residuals.append(code.initial_directional[0])
    evaluate = c.steps(code.eval_steps, checks=checks)
    conditions = c.conditions()
    init = (c.steps(code.init_steps, set_pre=getattr(c, "initial_discretes", ()), checks=checks)
            + conditions if code.init_steps is not None else None)
    start_checks = c.start_checks(plan.start_checks) if plan is not None else []
    whens = c.when_clauses()
    assertions = c.assertions()
    params = [f"    replace_object(m, {c.slots[name].vr}, {c.expr(c.model.variables[name].binding)});  "
              f"/* {c_comment(name)} */" if c.model.variables[name].type == ir.OBJECT else
              f"    {c.var(name)} = {c.expr(c.model.variables[name].binding)};  "
              f"/* {c_comment(name)} */" for name in code.parameter_order]
    destroy = _destroy_object(c, slots)   # (marks the destructors used: before the functions)
    guesses = [f"    {c.var(name)} = {c.expr(expr)};" for name, expr in code.start_guesses]
    return "\n".join(
        _preamble(c, slots, code.reduction, plan) + _modelica_functions(c) + residuals + assertions
        + _set_start_values(c, slots, code.solver_vrs)
        + _model_function("calculate_parameters", params, "calculated parameters", "MODEL_OK")
        + _model_function("evaluate", evaluate + conditions, "evaluation",
                          "assertions(m, 0)" if assertions else "MODEL_OK")
        + _initialize(guesses, init, start_checks, bool(assertions))
        + _model_function("fire_when_clauses", whens, "when-clauses", "MODEL_OK") + destroy
        + _model_definition(c, slots, guid, code, [len(b.tearing) for b in blocks],
                            [len(b.tearing) for b in linear],
                            sum(b.relations[1] for b in blocks)))


def _preamble(c: CModel, slots: list, reduction, plan) -> list:
    """The file's head: what it is, the summaries of the index reduction and of the
    initialization, the includes and helpers, and a macro per variable."""
    out = [f"/* model.c - generated by fmus from {c.model.name}. Do not edit: change the Modelica",
           " * source and rebuild.  The FMI API, integrators and solvers are in the runtime. */"]
    if reduction is not None:
        out += ["/* " + c_comment(line) + " */" for line in reduction.summary()]
    if plan is not None:
        out += ["/* " + c_comment(line) + " */" for line in plan.summary()]
    out += ["#include <math.h>", "#include \"model.h\"", HELPERS,
            "/* ---- variables, by value reference ---- */"]
    for s in slots:
        var = c.model.variables.get(s.name)
        unit = f" [{var.unit}]" if var is not None and var.unit else ""
        out.append(f"#define {s.macro} (m->{_ARRAY[s.type]}[{s.vr}])  /* {c_comment(s.name)}{unit} */")
    return out + [""]


def _destroy_object(c: CModel, slots: list) -> list:
    """destroy_object(m, k): external object number k given to its class's destructor."""
    objects = [s for s in slots if s.type == ir.OBJECT]
    if not objects:
        return []
    out = ["static void destroy_object(ModelInstance *m, size_t k) {",
           "    int bad_subscript = 0;   /* (a failed destructor has logged why) */",
           "    switch (k) {"]
    for s in objects:
        destructor = c.model.destructors[c.model.variables[s.name].binding.name]
        out.append(f"    case {s.vr}: {c.function_name(destructor)}(m, &bad_subscript, {s.macro}); "
                   f"break;  /* {c_comment(s.name)} */")
    return out + ["    default: break;", "    }", "    (void)bad_subscript;", "}", ""]


def _modelica_functions(c: CModel) -> list:
    """The Modelica functions the printed code calls (and those they call), with their
    prototypes first and the array accessors they use."""
    functions = []
    k = 0
    while k < len(c.used_functions):      # functions can call functions
        functions.append(c.function(c.model.functions[c.used_functions[k]]))
        k += 1
    if not functions:
        return []
    external = [c.model.functions[name].external for name in c.used_functions
                if c.model.functions[name].external is not None]
    c.c_sources = sorted({path for call in external for path in call.sources})
    includes = sorted({call.include for call in external if call.include})
    return (["/* ---- Modelica functions ---- */"] + includes + [_prototype(f) for f in functions] + [""]
            + [c.accessor(*key) for key in c.used_accessors] + functions + [""])


def _set_start_values(c: CModel, slots: list, solver_vrs: tuple) -> list:
    """set_start_values(): every slot's literal start value (0 where it has none; the solver
    parameters' defaults)."""
    out = ["", "static void set_start_values(ModelInstance *m) {"]
    for s in slots:
        if s.type == ir.OBJECT:   # made by calculate_parameters
            continue
        var = c.model.variables.get(s.name)
        value = "0"
        if var is not None and isinstance(var.start, ir.Const):
            value = c.expr(ir.Const(var.start.value, s.type) if s.type != ir.BOOLEAN
                           else ir.Const(bool(var.start.value), ir.BOOLEAN))
        elif s.vr == solver_vrs[0] and s.type == ir.INTEGER:
            value = "SOLVER_METHOD_DEFAULT"
        elif s.vr == solver_vrs[2] and s.type == ir.INTEGER:
            value = "SOLVER_MAX_STEPS_DEFAULT"
        out.append(f"    {s.macro} = {value};")
    return out + ["}", ""]


def _model_function(name: str, body: list, what: str, result: str) -> list:
    """`static int name(ModelInstance *m)`: body, then the report of a bad subscript in it
    (named `what`), then `return result;`."""
    return ([f"static int {name}(ModelInstance *m) {{", "    int bad_subscript = 0;"] + body
            + [_subscript_check("    ", what), f"    return {result};", "}", ""])


def _initialize(guesses: list, init, start_checks: list, assertions: bool) -> list:
    """initialize(): the start values computed from parameters, then the initialization
    problem's steps (init; None: the ordinary evaluation) and the checks of fixed start values
    it does not solve for."""
    out = ["static int initialize(ModelInstance *m) {",
           "    int bad_subscript = 0;",
           "    /* start values that depend on parameters (initial values of fixed "
           "states, guesses of the others) */"] + guesses
    if guesses:
        out.append("    start_values_set(m); /* pre() during initialisation: the start values */")
    finish = "    return assertions(m, 1);" if assertions else "    return MODEL_OK;"
    if init is None and not start_checks and not assertions:
        return out + [_subscript_check("    ", "initial values"), "    return evaluate(m);", "}", ""]
    if init is None:
        return out + [_subscript_check("    ", "initial values"),
                      "    if (evaluate(m) != MODEL_OK) return MODEL_ERROR;"] + start_checks + (
            [_subscript_check("    ", "fixed start values")] if start_checks else []) + [
            finish, "}", ""]
    return out + init + start_checks + [_subscript_check("    ", "initialization"), finish, "}", ""]


def _model_definition(c: CModel, slots: list, guid: str, code: ModelCode, block_sizes: list,
                      linear_sizes: list, n_block_relations: int) -> list:
    """The tables of the model (value references of the states and derivatives, ranges, names
    and kinds of the slots, when-conditions, messages, assertions, the linear blocks' sizes by
    slot) and the ModelDefinition that hands them and the model's functions to the runtime
    (runtime/model.h); block_sizes: the unknowns of every algebraic block; n_block_relations:
    their piece relations (analysis/loop_relations.py)."""
    model = c.model
    solver_vrs, zero_columns, directional = code.solver_vrs, code.zero_columns, code.directional
    defs = []
    text, linear_ref = _c_array("size_t", "linear_block_sizes", [str(n) for n in linear_sizes])
    defs.append(text)
    state_vrs = [str(c.slots[s].vr) for s in c.state_names]
    der_vrs = [str(c.slots[f"der({s})"].vr) for s in c.state_names]
    text, states_ref = _c_array("fmi2ValueReference", "state_vrs", state_vrs)
    defs.append(text)
    text, ders_ref = _c_array("fmi2ValueReference", "derivative_vrs", der_vrs)
    defs.append(text)
    nominals = [float(model.variables[s].nominal or 1.0) for s in c.state_names]   # (> 0)
    text, nominals_ref = _c_array("double", "state_nominals", [repr(x) for x in nominals]
                                  if any(x != 1.0 for x in nominals) else [])
    defs.append(text)
    text, zero_columns_ref = _c_array(
        "unsigned char", "zero_jacobian_column",
        [str(int(s in zero_columns)) for s in c.state_names] if zero_columns else [])
    defs.append(text)
    ranges = _real_ranges(model, [s for s in slots if s.type == ir.REAL])
    range_refs = []
    for name, bounds in zip(("real_min", "real_max"), ranges):
        text, ref = _c_array("double", name, [c.expr(ir.Const(b, ir.REAL)) for b in bounds])
        defs.append(text)
        range_refs.append(ref)
    for name, bounds in zip(("integer_min", "integer_max"),
                            _integer_ranges(model, [s for s in slots if s.type == ir.INTEGER])):
        text, ref = _c_array("int", name, bounds)
        defs.append(text)
        range_refs.append(ref)
    refs = {}
    for t in (ir.REAL, ir.INTEGER, ir.BOOLEAN):
        of_type = [s for s in slots if s.type == t]
        text, refs[t] = _c_array("char *const", f"{_ARRAY[t]}_names",
                                 [c_string(s.name) for s in of_type])
        defs.append(text)
        refs[t + "kinds"] = c_string("".join(s.kind for s in of_type))
        calculated = "".join("1" if s.name in code.overwritten_starts else "0" for s in of_type)
        refs[t + "calculated"] = c_string(calculated) if "1" in calculated else "NULL"
    initial_conditions = (
        [int(_mentions_phase(cond, "initial") and k not in model.initialized_conditions)
         for k, cond in enumerate(model.when_conditions)]
        + [int(k in model.initial_algorithm_conditions) for k in range(model.n_algorithm_conditions)])
    text, initial_ref = _c_array("unsigned char", "initial_conditions",
                                 [str(c) for c in initial_conditions] if any(initial_conditions)
                                 else [])
    defs.append(text)
    text, messages_ref = _c_array("char *const", "terminate_messages",
                                  [c_string(text) for text in model.terminate_messages])
    defs.append(text)
    text, assertions_ref = _c_array(
        "ModelAssertion", "assertion_table",
        [f"{{{c_string(a.message)}, {c_string(str(a.location))}, {int(a.warning)}}}"
         for a in model.assertions])
    defs.append(text)
    uses_terminal = any(_mentions_phase(e, "terminal") for e in _model_expressions(model))
    uses_homotopy = any(_mentions_phase(e, "homotopy") for e in _model_expressions(model))
    counts = {t: sum(1 for s in slots if s.type == t)
              for t in (ir.REAL, ir.INTEGER, ir.BOOLEAN, ir.OBJECT)}
    return [d for d in defs if d] + [
            "const ModelDefinition MODEL = {",
            f"    .guid = {c_string(guid)},",
            f"    .n_reals = {counts[ir.REAL]}, .n_integers = {counts[ir.INTEGER]}, "
            f".n_booleans = {counts[ir.BOOLEAN]},",
            f"    .n_states = {len(state_vrs)}, .state_vrs = {states_ref}, "
            f".derivative_vrs = {ders_ref}, .state_nominals = {nominals_ref},",
            f"    .zero_jacobian_column = {zero_columns_ref}, .autonomous = {int(code.autonomous)},",
            f"    .n_event_indicators = {model.n_relations}, "
            f".n_when_conditions = {len(model.when_conditions) + model.n_algorithm_conditions},",
            f"    .max_block_size = {max(block_sizes, default=0)},",
            f"    .n_linear_blocks = {len(linear_sizes)}, .linear_block_sizes = {linear_ref},",
            f"    .n_block_relations = {n_block_relations}, "
            f".n_loop_indicators = {code.n_loop_indicators},",
            f"    .n_time_events = {model.n_time_events}, .n_samples = {model.n_samples}, "
            f".n_delays = {model.n_delays},",
            f"    .initial_conditions = {initial_ref}, .uses_terminal = {int(uses_terminal)},",
            f"    .initial_equations = {int(code.init_steps is not None)}, "
            f".uses_homotopy = {int(uses_homotopy)},",
            f"    .n_terminate_messages = {len(model.terminate_messages)}, "
            f".terminate_messages = {messages_ref},",
            f"    .n_assertions = {len(model.assertions)}, .assertions = {assertions_ref},",
            f"    .real_kinds = {refs[ir.REAL + 'kinds']}, .integer_kinds = {refs[ir.INTEGER + 'kinds']}, "
            f".boolean_kinds = {refs[ir.BOOLEAN + 'kinds']},",
            f"    .real_names = {refs[ir.REAL]}, .integer_names = {refs[ir.INTEGER]}, "
            f".boolean_names = {refs[ir.BOOLEAN]},",
            f"    .real_calculated = {refs[ir.REAL + 'calculated']}, "
            f".integer_calculated = {refs[ir.INTEGER + 'calculated']}, "
            f".boolean_calculated = {refs[ir.BOOLEAN + 'calculated']},",
            f"    .real_min = {range_refs[0]}, .real_max = {range_refs[1]},",
            f"    .integer_min = {range_refs[2]}, .integer_max = {range_refs[3]},",
            f"    .solver_method_vr = {solver_vrs[0]}, .solver_step_vr = {solver_vrs[1]}, "
            f".solver_max_steps_vr = {solver_vrs[2]},",
            "    .set_start_values = set_start_values,",
            "    .calculate_parameters = calculate_parameters,",
            "    .initialize = initialize,",
            "    .evaluate = evaluate,",
            "    .fire_when_clauses = fire_when_clauses,",
            "    .directional = directional," if directional[0] is not None else
            f"    .no_directional = {c_string(directional[1])},",
            *(["    .directional_initial = directional_initial,"]
              if code.initial_directional[0] is not None else []),
            *([f"    .no_directional_initial = {c_string(code.initial_directional[1])},"]
              if code.initial_directional[1] is not None else []),
            *([f"    .no_output_derivatives = {c_string(c.no_time_derivative)},"]
              if directional[0] is not None and getattr(c, "no_time_derivative", None) else []),
            *([f"    .n_objects = {counts[ir.OBJECT]}, .destroy_object = destroy_object,"]
              if counts[ir.OBJECT] else []),
            "};", ""]


def _real_ranges(model: ir.FlatModel, real_slots: list) -> tuple:
    """(mins, maxs) of the Reals in value-reference order, +-inf where the model gives none;
    two empty lists when no Real has a range."""
    variables = [model.variables.get(s.name) for s in real_slots]
    mins = [v.min if v is not None and v.min is not None else -math.inf for v in variables]
    maxs = [v.max if v is not None and v.max is not None else math.inf for v in variables]
    if all(b == -math.inf for b in mins) and all(b == math.inf for b in maxs):
        return [], []
    return mins, maxs


def _integer_ranges(model: ir.FlatModel, integer_slots: list) -> tuple:
    """(mins, maxs) of the Integers in value-reference order as C literals (the int's limits
    where the model gives none), as modelDescription.xml writes them (int(min), int(max)); two
    empty lists when no Integer has a range."""
    variables = [model.variables.get(s.name) for s in integer_slots]
    mins = [v.min if v is not None else None for v in variables]
    maxs = [v.max if v is not None else None for v in variables]
    if all(b is None for b in mins + maxs):
        return [], []
    return ([str(int(b)) if b is not None else "(-2147483647 - 1)" for b in mins],
            [str(int(b)) if b is not None else "2147483647" for b in maxs])


def _prototype(function_text: str) -> str:
    for line in function_text.splitlines():
        if line.startswith("static "):
            return line.rstrip(" {") + ";"
    raise ValueError("no function header")


def _strides(shape):
    strides, acc = [], 1
    for n in reversed(shape):
        strides.insert(0, acc)
        acc *= n
    return strides
