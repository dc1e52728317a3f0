"""How each sorted block is solved.

A one-equation block whose unknown enters linearly becomes an explicit assignment
(`v = -b/a` from `a*v + b = 0`, with a and b free of v).  Every other block is torn: the
equations that can be solved explicitly for one of the block's unknowns, given the others,
become assignments inside the residual function, so the runtime solves only for the few tearing
variables - by Newton's method, or directly where linear_blocks.py proves the residuals affine
in them.  Tearing does not solve through a division by an expression that can be zero while
the model runs (a Lagrange multiplier from `m a = -lambda x / L`, zero where x is): only by a
constant or by parameters non-zero at their values; another choice of tearing variables avoids
the others.
"""
from __future__ import annotations

from dataclasses import dataclass

from .. import ir
from ..errors import ModelError
from .structure import Block, derivative_name, incidence, sort_equations

ZERO, ONE = ir.Const(0.0), ir.Const(1.0)


@dataclass
class Assignment:
    target: str          # variable name ('der(x)' for a derivative)
    value: object        # expression
    equation: ir.Equation


@dataclass
class NonlinearBlock:
    """Newton on `tearing` (variable names); `inner` assignments are computed from them in
    order, then `residuals` (equations) must vanish.  `linear`: the Jacobian
    (linear_blocks.LinearJacobian) of a block whose residuals are affine in `tearing`, which
    is solved directly instead."""
    tearing: list
    inner: list          # Assignment
    residuals: list      # ir.Equation
    index: int = 0       # numbered by codegen
    relations: tuple = (0, 0)   # (first, count) of its piece relations (loop_relations.py)
    slot: int = 0        # a linear block's slot in solve_linear's cache, numbered by build
    linear: object = None


@dataclass
class MixedBlock:
    """A block with discrete unknowns, each given by an equation of its own (the ideal
    diode's `off = s < 0` with s in the loop): `steps` solve the Reals with the discretes as
    they are, then `discretes` (Assignments) compute those again, until they no longer change.
    Between events the relations they come from are frozen (MLS 8.5), so one pass; at an event
    this is the fixed-point iteration of the mixed system."""
    steps: list          # Assignment, NonlinearBlock or MixedBlock
    discretes: list      # Assignment
    index: int = 0       # numbered by build


def leaves(steps: list):
    """The Assignments and NonlinearBlocks of steps in evaluation order, a MixedBlock's own
    (its steps, then its discretes) in its place."""
    for step in steps:
        if isinstance(step, MixedBlock):
            yield from leaves(step.steps)
            yield from step.discretes
        else:
            yield step


def _is_zero(e):
    return isinstance(e, ir.Const) and e.type != ir.BOOLEAN and e.value == 0


def _is_one(e):
    return isinstance(e, ir.Const) and e.type != ir.BOOLEAN and e.value == 1


def add(a, b):
    if _is_zero(a):
        return b
    if _is_zero(b):
        return a
    return ir.Op("+", (a, b))


def neg(a):
    if isinstance(a, ir.Op) and a.op == "neg":
        return a.args[0]
    if isinstance(a, ir.Const) and a.type != ir.BOOLEAN:
        return ir.Const(-a.value if a.value else a.value, a.type)
    return ir.Op("neg", (a,))


def sub(a, b):
    if _is_zero(b):
        return a
    if _is_zero(a):
        return neg(b)
    return ir.Op("-", (a, b))


def mul(a, b):
    if _is_zero(a) or _is_zero(b):
        return ZERO
    if _is_one(a):
        return b
    if _is_one(b):
        return a
    return ir.Op("*", (a, b))


def div(a, b):
    if _is_zero(a):
        return ZERO
    if _is_one(b):
        return a
    return ir.Op("/", (a, b))


def _is_target(node, name):
    if isinstance(node, ir.Ref):
        return node.name == name
    if isinstance(node, ir.Der):
        return derivative_name(node.name) == name
    return False


def contains(e, name: str, arrays: dict) -> bool:
    return bool(incidence(e, {name}, arrays))


def linear_form(e, name: str, arrays: dict):
    """(a, b) with e == a*name + b and a, b free of name; None if e is not linear in name."""
    if _is_target(e, name):
        return ONE, ZERO
    if not contains(e, name, arrays):
        return ZERO, e
    if isinstance(e, ir.Op):
        if e.op == "neg":
            inner = linear_form(e.args[0], name, arrays)
            return None if inner is None else (neg(inner[0]), neg(inner[1]))
        if e.op in ("+", "-"):
            left = linear_form(e.args[0], name, arrays)
            right = linear_form(e.args[1], name, arrays)
            if left is None or right is None:
                return None
            combine = add if e.op == "+" else sub
            return combine(left[0], right[0]), combine(left[1], right[1])
        if e.op == "*":
            lhs, rhs = e.args
            if not contains(lhs, name, arrays):
                inner = linear_form(rhs, name, arrays)
                return None if inner is None else (mul(lhs, inner[0]), mul(lhs, inner[1]))
            if not contains(rhs, name, arrays):
                inner = linear_form(lhs, name, arrays)
                return None if inner is None else (mul(inner[0], rhs), mul(inner[1], rhs))
            return None
        if e.op == "/" and not contains(e.args[1], name, arrays):
            inner = linear_form(e.args[0], name, arrays)
            return None if inner is None else (div(inner[0], e.args[1]), div(inner[1], e.args[1]))
    if isinstance(e, ir.If) and not any(contains(c, name, arrays) for c, _ in e.branches):
        forms = [linear_form(v, name, arrays) for _, v in e.branches]
        other = linear_form(e.otherwise, name, arrays)
        if other is None or any(f is None for f in forms):
            return None
        conds = [c for c, _ in e.branches]
        return (ir.If(tuple(zip(conds, (f[0] for f in forms))), other[0]),
                ir.If(tuple(zip(conds, (f[1] for f in forms))), other[1]))
    return None


def explicit_solution(eq: ir.Equation, name: str, arrays: dict, what: str = "Real"):
    """The expression for `name` from `eq` if it can be solved explicitly, else None."""
    r = eq.residual
    if what != ir.REAL:
        # Integer/Boolean: only the form v = expr (or expr = v).
        if isinstance(r, ir.Op) and r.op == "-":
            lhs, rhs = r.args
            if _is_target(lhs, name) and not contains(rhs, name, arrays):
                return rhs
            if _is_target(rhs, name) and not contains(lhs, name, arrays):
                return lhs
        return None
    form = linear_form(r, name, arrays)
    if form is None:
        return None
    a, b = form
    if isinstance(a, ir.Const) and a.value == 0:
        return None
    return neg(b) if _is_one(a) else (b if isinstance(a, ir.Const) and a.value == -1
                                      else div(neg(b), a))


def solve_blocks(blocks: list, types: dict, arrays: dict, fixed: dict | None = None) -> list:
    """Assignment, NonlinearBlock or MixedBlock for every block, in order.
    types: variable name -> ir type ('der(x)' is Real); fixed: the parameters and constants
    with their default values (a torn block divides only by expressions of these that are
    not zero there).
    Raises ModelError for a block it cannot solve (a discrete unknown inside a loop without an
    equation that gives it explicitly, or one not given explicitly)."""
    result = []
    for block in blocks:
        if len(block.equations) == 1:
            eq, name = block.equations[0], block.unknowns[0]
            vtype = types.get(name, ir.REAL)
            value = explicit_solution(eq, name, arrays, vtype)
            if value is not None:
                result.append(Assignment(name, value, eq))
                continue
            if vtype != ir.REAL:
                raise ModelError(f"{eq.location}: the {vtype} variable {name} must be given "
                                 f"explicitly ({name} = ...), not implicitly by: {eq.text}")
        if any(types.get(v, ir.REAL) != ir.REAL for v in block.unknowns):
            result.append(_mixed(block, types, arrays, fixed))
        else:
            result.append(_tear(block, types, arrays, fixed or {}))
    return result


def _mixed(block: Block, types: dict, arrays: dict, fixed: dict | None) -> MixedBlock:
    """The MixedBlock of a block with discrete unknowns: each discrete from the first equation
    that gives it explicitly, the rest sorted and solved with the discretes known.  Raises
    ModelError naming a discrete no equation of the block gives explicitly."""
    discretes, taken = [], set()
    for name in (v for v in block.unknowns if types.get(v, ir.REAL) != ir.REAL):
        for eq in block.equations:
            value = None if id(eq) in taken else explicit_solution(eq, name, arrays, types[name])
            if value is not None:
                discretes.append(Assignment(name, value, eq))
                taken.add(id(eq))
                break
        else:
            places = ", ".join(sorted({str(e.location) for e in block.equations}))
            raise ModelError(f"{places}: the {types[name]} variable {name} is part of an "
                             f"algebraic loop with {_names(block.unknowns)}, and no equation of "
                             f"the loop gives it explicitly ({name} = ...); discrete variables "
                             "cannot be solved for by iteration (break the loop with pre())")
    names = {a.target for a in discretes}
    rest = [eq for eq in block.equations if id(eq) not in taken]
    reals = [v for v in block.unknowns if v not in names]
    inner = sort_equations(rest, reals, arrays, [], "a mixed block")
    return MixedBlock(solve_blocks(inner, types, arrays, fixed), discretes)


def _safe_divisor(eq: ir.Equation, name: str, arrays: dict, fixed: dict) -> bool:
    """Whether solving eq for name divides by nothing that can be zero at run time: the
    coefficient of name is a constant, or an expression of parameters, non-zero at their
    values.  (Inside a torn block, a coefficient such as x*b, zero at x = 0, would make the
    residual function infinite where Newton's method itself has no difficulty.)"""
    form = linear_form(eq.residual, name, arrays)
    if form is None:
        return False
    a = form[0]
    if any(isinstance(n, (ir.Der, ir.Pre, ir.Element, ir.FunctionCall, ir.ArrayArg))
           or (isinstance(n, ir.Ref) and n.name not in fixed) for n in ir.walk(a)):
        return False
    try:
        return ir.evaluate(a, fixed) != 0
    except (KeyError, TypeError, ValueError, ZeroDivisionError, OverflowError):
        return False


def _tear(block: Block, types: dict, arrays: dict, fixed: dict) -> NonlinearBlock:
    unknown = set(block.unknowns)
    open_eqs = list(block.equations)
    inner, tearing = [], []
    mentions = {id(eq): incidence(eq.residual, unknown, arrays) for eq in open_eqs}
    while True:
        progress = True
        while progress:
            progress = False
            for eq in list(open_eqs):
                left = mentions[id(eq)] & unknown
                if len(left) != 1:
                    continue
                (name,) = left
                value = explicit_solution(eq, name, arrays)
                if value is None or not _safe_divisor(eq, name, arrays, fixed):
                    continue
                inner.append(Assignment(name, value, eq))
                unknown.discard(name)
                open_eqs.remove(eq)
                progress = True
        if not unknown:
            break
        # Tear the unknown that the most open equations mention.
        counts = {v: sum(v in mentions[id(eq)] for eq in open_eqs) for v in unknown}
        chosen = max(block.unknowns, key=lambda v: (counts.get(v, -1), -block.unknowns.index(v)))
        tearing.append(chosen)
        unknown.discard(chosen)
    return NonlinearBlock(tearing=tearing, inner=inner, residuals=open_eqs)


def _names(names) -> str:
    return ", ".join(names[:8]) + (", ..." if len(names) > 8 else "")
