"""The exporter's intermediate representation: a flat, scalar model.

`flatten.py` builds it from rumoca's flattened model; `structure.py` sorts its equations;
`codegen.py` prints it as C.  Expressions are immutable trees of the node classes below.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

REAL, INTEGER, BOOLEAN = "Real", "Integer", "Boolean"
# Types that only external functions take: a String argument (a constant, known when the model
# is translated) and an external object (MLS 12.9.7: a parameter that its constructor makes).
STRING, OBJECT = "String", "ExternalObject"


@dataclass(frozen=True)
class Location:
    """A place in the Modelica source, for error messages."""
    file: str
    line: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}"


# ---- expressions ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Const:
    value: float | int | bool
    type: str = REAL


@dataclass(frozen=True)
class Ref:
    """A scalar model variable by its flat name (array elements as 'x[2]' or 'k[1,3]'),
    or the built-in 'time'."""
    name: str


@dataclass(frozen=True)
class Der:
    """der(state)."""
    name: str


@dataclass(frozen=True)
class Pre:
    """pre(discrete variable).  `edge`: as change() and edge() read it, which for a variable a
    when-clause assigns is its value before the when-clauses of the last event iteration fired
    (they fire after the equations are evaluated, so pre() itself already has their values)."""
    name: str
    edge: bool = False


@dataclass(frozen=True)
class Op:
    """Arithmetic or logical operator: + - * / ^ neg and or not."""
    op: str
    args: tuple


@dataclass(frozen=True)
class Relation:
    """A comparison.  `event` is the index of its event indicator, or None inside noEvent,
    smooth, functions and when-free Integer comparisons that cannot cross continuously.
    `time_event` is the index of its time event instead when it compares `time` (lhs) with a
    discrete-time expression (rhs): the runtime knows when it changes and steps to that time.
    `piece` numbers a relation of an algebraic loop, which solve_nonlinear can hold while it
    solves the loop's pieces (analysis/loop_relations.py); such a relation's `event` is the
    indicator only Model Exchange uses."""
    op: str  # < <= > >= == <>
    lhs: object
    rhs: object
    event: int | None = None
    time_event: int | None = None
    piece: int | None = None


@dataclass(frozen=True)
class Sample:
    """sample(start, interval): true at the instants start + k*interval (k = 0, 1, ...), time
    events of their own, number `index` of the model's samples."""
    start: object
    interval: object
    index: int


@dataclass(frozen=True)
class DelayDerivative:
    """The directional derivative of the Delay (value, delay_time, delay_max, index) whose
    arguments have the derivatives d_value and d_delay_time, the time d_time: that of the
    runtime's interpolation of the history, whose recorded points are fixed (delayed_derivative
    in delays.c)."""
    value: object
    delay_time: object
    delay_max: object
    index: int
    d_value: object
    d_delay_time: object
    d_time: object


@dataclass(frozen=True)
class Delay:
    """delay(value, delay_time, delay_max): value at time - delay_time from the runtime's
    history of it, number `index` of the model's delays."""
    value: object
    delay_time: object
    delay_max: object
    index: int


@dataclass(frozen=True)
class Phase:
    """initial() or terminal() (name): true during the initialization, or at the end of the
    simulation."""
    name: str


@dataclass(frozen=True)
class Call:
    """A built-in mathematical function (sin, abs, min, ...)."""
    name: str
    args: tuple


@dataclass(frozen=True)
class FunctionCall:
    """A call of a Modelica function of the model; array arguments are ArrayArg.  The value is
    the function's output number `output` (0-based), element `index` (row-major, 0-based) of
    it if it is an array."""
    name: str
    args: tuple
    output: int = 0
    index: int | None = None


@dataclass(frozen=True)
class ArrayArg:
    """A whole array (or a row of a 2-D array) passed to a function.
    base: flat name of the array variable; row: subscript expression for `a[row, :]`, or None;
    elements: for an array literal, the element expressions instead of a variable."""
    base: str | None
    shape: tuple
    row: object = None
    elements: tuple = ()


@dataclass(frozen=True)
class Element:
    """An element of a parameter or discrete array with subscripts known only at run time
    (e.g. `ratios[gear]`).  The subscripts are 1-based expressions."""
    base: str
    shape: tuple
    subscripts: tuple


@dataclass(frozen=True)
class If:
    branches: tuple  # ((condition, value), ...)
    otherwise: object


# Function bodies only
@dataclass(frozen=True)
class Local:
    """A function's input, output or local variable."""
    name: str


@dataclass(frozen=True)
class LocalElement:
    name: str
    subscripts: tuple


@dataclass(frozen=True)
class Size:
    name: str
    dim: int


Expr = (Const | Ref | Der | Pre | Op | Relation | Sample | Delay | DelayDerivative | Phase | Call
        | FunctionCall | ArrayArg | Element | If | Local | LocalElement | Size)


def children(e) -> tuple:
    """The sub-expressions of e."""
    if isinstance(e, Op):
        return e.args
    if isinstance(e, Relation):
        return (e.lhs, e.rhs)
    if isinstance(e, Sample):
        return (e.start, e.interval)
    if isinstance(e, Delay):
        return (e.value, e.delay_time, e.delay_max)
    if isinstance(e, DelayDerivative):
        return (e.value, e.delay_time, e.delay_max, e.d_value, e.d_delay_time, e.d_time)
    if isinstance(e, (Call, FunctionCall)):
        return e.args
    if isinstance(e, If):
        return tuple(x for pair in e.branches for x in pair) + (e.otherwise,)
    if isinstance(e, ArrayArg):
        return e.elements + ((e.row,) if e.row is not None else ())
    if isinstance(e, (Element, LocalElement)):
        return e.subscripts
    return ()


def rewrite(e, f):
    """e with each node n for which f(n) is not None replaced by f(n) (its children first)."""
    if isinstance(e, Op):
        e = Op(e.op, tuple(rewrite(a, f) for a in e.args))
    elif isinstance(e, Relation):
        e = replace(e, lhs=rewrite(e.lhs, f), rhs=rewrite(e.rhs, f))
    elif isinstance(e, Delay):
        e = replace(e, value=rewrite(e.value, f), delay_time=rewrite(e.delay_time, f),
                    delay_max=rewrite(e.delay_max, f))
    elif isinstance(e, Sample):
        e = replace(e, start=rewrite(e.start, f), interval=rewrite(e.interval, f))
    elif isinstance(e, (Call, FunctionCall)):
        e = replace(e, args=tuple(rewrite(a, f) for a in e.args))
    elif isinstance(e, If):
        e = If(tuple((rewrite(c, f), rewrite(v, f)) for c, v in e.branches),
               rewrite(e.otherwise, f))
    elif isinstance(e, ArrayArg) and e.elements:
        e = replace(e, elements=tuple(rewrite(x, f) for x in e.elements))
    elif isinstance(e, Element):
        e = replace(e, subscripts=tuple(rewrite(s, f) for s in e.subscripts))
    new = f(e)
    return e if new is None else new


def walk(e):
    """Yields e and all its sub-expressions, depth first."""
    yield e
    for c in children(e):
        yield from walk(c)


# ---- the flat model ------------------------------------------------------------------------

@dataclass
class Variable:
    name: str                    # flat scalar name, e.g. 'body.v' or 'tab[2]'
    type: str                    # REAL, INTEGER, BOOLEAN
    variability: str             # 'constant', 'parameter', 'discrete', 'continuous'
    causality: str               # 'input', 'output', 'local'
    start: object = None         # expression or None
    fixed: bool | None = None
    binding: object = None       # parameter binding expression
    unit: str | None = None
    display_unit: str | None = None
    description: str | None = None
    min: float | None = None
    max: float | None = None
    nominal: float | None = None
    array: str | None = None  # name of the array this element belongs to
    location: Location | None = None
    enumeration: str | None = None   # an Integer holding an enumeration of this type (its ordinal)
    state_select: str = "default"   # 'never', 'avoid', 'default', 'prefer', 'always'


@dataclass
class Equation:
    residual: object             # expression that equals zero
    location: Location | None
    text: str                    # short human-readable form, for messages


@dataclass
class WhenClause:
    """One `when` (with its `elsewhen` branches): ((conditions, actions), ...).
    conditions: indices into the model's when-condition list; actions, in order: assignments
    (target, expr), Reinit and Terminate."""
    branches: list
    location: Location | None


@dataclass(frozen=True)
class Reinit:
    """reinit(state, value) in a when-clause, done only where `condition` holds (an if-equation
    around it; None: always)."""
    state: str
    value: object
    condition: object = None


def map_action(action, f):
    """A when-clause action (an assignment (target, expr), Reinit or Terminate) with f applied
    to each of its expressions."""
    if isinstance(action, tuple):
        return action[0], f(action[1])
    condition = None if action.condition is None else f(action.condition)
    if isinstance(action, Reinit):
        return replace(action, value=f(action.value), condition=condition)
    return replace(action, condition=condition)


@dataclass(frozen=True)
class Terminate:
    """terminate(message) in a when-clause: number `index` of the model's terminate messages,
    where `condition` holds (None: always)."""
    message: str
    index: int
    condition: object = None


@dataclass
class Assertion:
    """assert(condition, message, level): the simulation fails (a warning is logged, for
    AssertionLevel.warning) where the condition is false; `initial`: of an initial equation
    section, checked during the initialization only."""
    condition: object
    message: str
    warning: bool
    initial: bool
    location: Location | None


@dataclass
class Statement:
    kind: str                    # 'assign', 'call', 'for', 'while', 'if', 'when', 'assert',
                                 # 'return', 'break'
    target: object = None        # Local or LocalElement for 'assign'; loop variable name for 'for';
                                 # for 'call' (`(a, b) := f(x)`) a tuple of Local or None per output;
                                 # for 'assert' (message parts, where): the message's texts and
                                 # (value, printf conversion) of its String(x), its condition the value
    value: object = None         # expression ('assign'), range (start, step, stop) for 'for', cond for 'while'
    body: list = field(default_factory=list)
    branches: list = field(default_factory=list)   # 'if': [(cond, [stmts]), ...]; 'when':
    # [(((number among the algorithms' when-conditions, cond), ...), [stmts]), ...]
    otherwise: list = field(default_factory=list)


@dataclass
class FunctionArg:
    name: str
    type: str
    ndims: int                   # 0 scalar, 1 or 2 array
    shape: tuple = ()            # local arrays: size expressions


@dataclass
class Function:
    name: str
    inputs: list
    outputs: list
    locals: list
    body: list
    location: Location | None = None
    # annotation(derivative = ...): (name of the derivative function, one of 'Differentiate',
    # 'ZeroDerivative', 'NoDerivative' per input), or None
    derivative: tuple | None = None
    external: ExternalCall | None = None   # an external "C" function: its body is the call


@dataclass(frozen=True)
class ExternalCall:
    """The C call an external function is (MLS 12.9): the C function's name, its arguments
    (expressions of the Modelica function's inputs and outputs: Local, Size, ...; an output
    among them is passed by pointer), the output its value is assigned to (None: void), the
    C header to include and the C source files that define it (compiled into the FMU)."""
    c_name: str
    args: tuple
    returns: str | None
    include: str
    sources: tuple


@dataclass
class FlatModel:
    name: str
    description: str
    variables: dict              # name -> Variable (insertion order = declaration order)
    arrays: dict                 # array name -> (shape, [element names in row-major order])
    equations: list
    initial_equations: list
    when_clauses: list
    when_conditions: list        # expressions (Boolean)
    functions: dict              # name -> Function
    n_relations: int
    source_files: list
    # enumeration type name -> (description, [(literal, description), ...] in ordinal order)
    enumerations: dict = field(default_factory=dict)
    experiment: dict = field(default_factory=dict)   # the experiment annotation: StopTime ...
    n_time_events: int = 0       # relations of time with a discrete-time expression
    n_samples: int = 0
    n_delays: int = 0
    terminate_messages: list = field(default_factory=list)   # of terminate(), by index
    # when-conditions of when-statements in algorithm sections, numbered after when_conditions
    n_algorithm_conditions: int = 0
    # those of them that read initial(): the statement fires at the end of the initialization
    initial_algorithm_conditions: frozenset = frozenset()
    # what the first branch of a when-clause on initial() assigns: its equations are initial
    # equations (MLS 8.6: active during the initialization), and its conditions, which do not
    # fire again when the initialization ends
    initial_when_targets: tuple = ()
    initialized_conditions: frozenset = frozenset()
    assertions: list = field(default_factory=list)   # Assertion
    # external objects (variables of type OBJECT): constructor function -> destructor function
    destructors: dict = field(default_factory=dict)


# ---- reading expressions -------------------------------------------------------------------

_PRECEDENCE = {"or": 1, "and": 2, "not": 3, "rel": 4, "+": 5, "-": 5, "*": 6, "/": 6,
               "neg": 7, "^": 8}


def format_expr(e, parent: int = 0) -> str:
    """Modelica-like text of an expression, for messages and comments in generated code."""
    def wrap(text, prec):
        return f"({text})" if prec < parent else text
    if isinstance(e, Const):
        if e.type == BOOLEAN:
            return "true" if e.value else "false"
        return repr(e.value) if e.type == REAL else str(e.value)
    if isinstance(e, (Ref, Local)):
        return e.name
    if isinstance(e, Der):
        return f"der({e.name})"
    if isinstance(e, Pre):
        return f"pre({e.name})"
    if isinstance(e, Op):
        if e.op == "neg":
            return wrap("-" + format_expr(e.args[0], 7), 7)
        if e.op == "not":
            return wrap("not " + format_expr(e.args[0], 3), 3)
        p = _PRECEDENCE[e.op]
        right = p + 1 if e.op in ("-", "/", "^") else p
        return wrap(f"{format_expr(e.args[0], p)} {e.op} {format_expr(e.args[1], right)}", p)
    if isinstance(e, Relation):
        return wrap(f"{format_expr(e.lhs, 5)} {e.op} {format_expr(e.rhs, 5)}", 4)
    if isinstance(e, Sample):
        return f"sample({format_expr(e.start)}, {format_expr(e.interval)})"
    if isinstance(e, Delay):
        return f"delay({format_expr(e.value)}, {format_expr(e.delay_time)}, {format_expr(e.delay_max)})"
    if isinstance(e, DelayDerivative):
        return (f"d(delay({format_expr(e.value)}, {format_expr(e.delay_time)}, "
                f"{format_expr(e.delay_max)}))")
    if isinstance(e, Phase):
        return f"{e.name}()"
    if isinstance(e, FunctionCall) and (e.output or e.index is not None):
        which = f"output {e.output + 1}" + (f", element {e.index + 1}" if e.index is not None else "")
        return f"{e.name}({', '.join(format_expr(a) for a in e.args)})[{which}]"
    if isinstance(e, (Call, FunctionCall)):
        return f"{e.name}({', '.join(format_expr(a) for a in e.args)})"
    if isinstance(e, ArrayArg):
        if e.base is None:
            return "{" + ", ".join(format_expr(x) for x in e.elements) + "}"
        return f"{e.base}[{format_expr(e.row)}, :]" if e.row is not None else e.base
    if isinstance(e, (Element, LocalElement)):
        return f"{e.base if isinstance(e, Element) else e.name}[{', '.join(format_expr(s) for s in e.subscripts)}]"
    if isinstance(e, Size):
        return f"size({e.name}, {e.dim})"
    if isinstance(e, If):
        text = " else".join(f"if {format_expr(c)} then {format_expr(v)}" for c, v in e.branches)
        return wrap(f"{text} else {format_expr(e.otherwise)}", 0)
    raise TypeError(f"cannot format {e!r}")


_PY_MATH = {
    "abs": abs, "sqrt": math.sqrt, "sin": math.sin, "cos": math.cos, "tan": math.tan,
    "asin": math.asin, "acos": math.acos, "atan": math.atan, "atan2": math.atan2,
    "sinh": math.sinh, "cosh": math.cosh, "tanh": math.tanh, "exp": math.exp, "log": math.log,
    "log10": math.log10, "min": min, "max": max, "floor": math.floor, "ceil": math.ceil,
    "integer": math.floor, "sign": lambda x: (x > 0) - (x < 0),
    "div": lambda a, b: int(a / b), "mod": lambda a, b: a - math.floor(a / b) * b,
    "rem": lambda a, b: a - int(a / b) * b,
}


def evaluate(e, values: dict):
    """Value of an expression given the values of the variables it references (by name).
    Raises KeyError for a variable missing from `values`, TypeError for nodes it cannot
    evaluate (function calls, arrays)."""
    if isinstance(e, Const):
        return e.value
    if isinstance(e, Ref):
        return values[e.name]
    if isinstance(e, Op):
        a = [evaluate(x, values) for x in e.args]
        if e.op == "neg":
            return -a[0]
        if e.op == "not":
            return not a[0]
        if e.op == "and":
            return a[0] and a[1]
        if e.op == "or":
            return a[0] or a[1]
        if e.op == "/":
            return a[0] / a[1]
        if e.op == "^":
            return float(a[0]) ** a[1]
        return {"+": a[0] + a[1], "-": a[0] - a[1], "*": a[0] * a[1]}[e.op]
    if isinstance(e, Relation):
        x, y = evaluate(e.lhs, values), evaluate(e.rhs, values)
        return {"<": x < y, "<=": x <= y, ">": x > y, ">=": x >= y, "==": x == y,
                "<>": x != y}[e.op]
    if isinstance(e, Call):
        return _PY_MATH[e.name](*[evaluate(x, values) for x in e.args])
    if isinstance(e, If):
        for c, v in e.branches:
            if evaluate(c, values):
                return evaluate(v, values)
        return evaluate(e.otherwise, values)
    raise TypeError(f"cannot evaluate {type(e).__name__}")
