"""The initialization problem (MLS 8.6) and the account of every fixed start value.

MLS 8.6 makes each `fixed = true` start value an equation of the initialization problem: for a
continuous-time Real `v = v.start`, for a discrete-time variable `pre(v) = v.start`.  A state's
is its initial value; any other continuous variable's (an algebraic one, or a variable that
index reduction did not keep as a state) is an initial equation, solved together with the
model's equations and initial equations for the states without a fixed start, the
derivatives and the algebraic variables.

`plan(model, roles, ...)` builds that problem by a matching in priority order: the model's
equations, then its initial equations, then the fixed start values of non-states, then - the
freedom MLS 8.6 leaves a tool when too few initial conditions are given - the start values of
the states without a fixed one.  A matching grown by augmenting paths never unmatches an
equation, so each equation is kept if it is independent, structurally, of those before it:
- a fixed start of a non-state that is kept becomes an initial equation;
- one that is not kept is redundant: the other initial conditions already determine its
  variable, and the generated code checks at initialization that they give it its fixed start
  value (a consistent over-determined problem, as other tools treat it), and fails naming it
  where they do not;
- a model equation or initial equation that is not kept, or an unknown no equation is left to
  determine, makes the problem ill-posed: the exporter refuses, naming them.
Every fixed start value of the flat model ends in one of these (`Account`), listed in the
generated model.c; `check_accounts` is the guard that no fixed start is left out.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from .. import ir
from ..errors import ModelError
from .solve import leaves
from .structure import ALL_PARAMETERS, PARAMETERS, Role, Roles, algorithm_when_outputs, augment, incidence

# How a fixed start value is honoured (Account.how)
STATE = "the initial value of a state"
EQUATION = "the initial equation {v} = {v}.start"
CHECKED = ("the initial equation {v} = {v}.start, redundant: the other initial conditions "
           "determine {v}, and the FMU checks at initialization that they give it its start")
PRE = "pre({v}) = {v}.start, of a discrete-time variable"
INPUT = "the start value of an input (its value until the importer sets it)"


@dataclass
class Account:
    """What became of the fixed start value of variable `name`, per the MLS section `rule`."""
    name: str
    start: object
    how: str
    rule: str = "MLS 8.6"
    equation: ir.Equation | None = None    # its initial equation (EQUATION)

    def line(self) -> str:
        return (f"{self.name} (start {ir.format_expr(self.start)}): "
                f"{self.how.format(v=self.name)} ({self.rule})")


@dataclass
class Plan:
    """The initialization problem.  equations is None when it is the evaluation of the model
    with the states at their start values (no initial equations, no fixed start of a
    non-state to solve for, no parameter computed in initialization); else the equations and
    their unknowns, for structure.sort_equations."""
    equations: list | None
    unknowns: list
    free_states: list          # states the initialization solves for (the others: their start)
    discretes: list            # discrete variables that initial equations give (pre(v) = v)
    start_checks: list         # (variable, its fixed start, why it is only checked)
    accounts: list             # Account, one per fixed start value of a non-parameter
    what: str = ""
    warnings: list = field(default_factory=list)
    parameters: list = field(default_factory=list)   # parameters the initialization computes

    def summary(self) -> list:
        """Lines for the generated code's header: every fixed start value and what became of
        it."""
        lines = []
        if self.accounts:
            lines += (["Fixed start values (MLS 8.6), each accounted for:"]
                      + [f"  {a.line()}" for a in self.accounts])
        if self.parameters:
            lines.append("Parameters computed by the initialization (fixed = false, MLS 8.6): "
                         + ", ".join(self.parameters))
        return lines


def _start_of(var: ir.Variable):
    """The start value (MLS 4.8.7: 0, false, the first literal, without one)."""
    if var.start is not None:
        return var.start
    return ir.Const(False, ir.BOOLEAN) if var.type == ir.BOOLEAN else ir.Const(
        0, ir.INTEGER) if var.type == ir.INTEGER else ir.Const(0.0)


def _equation(name: str, value, var: ir.Variable, what: str) -> ir.Equation:
    return ir.Equation(ir.Op("-", (ir.Ref(name), value)), var.location,
                       f"{name} = {ir.format_expr(value)} ({what})")


def pre_values_as_starts(model: ir.FlatModel, roles: Roles) -> ir.FlatModel:
    """The model with each initial equation `pre(v) = e` (either side) of a Boolean or Integer
    v that no when-clause or when-statement assigns (Blocks.Logical.OnOffController's `y = pre(y) and ... or ...`
    with `pre(y) = pre_y_start`) taken as v's start value, when e is made of parameters and
    constants and v's start is not fixed otherwise: at initialization pre(v) is v's start value
    (the runtime's start_values_set), so the equation gives pre(v) its value and v keeps its
    own equation.  Any other such equation is left to plan(), which names it."""
    kind = roles.kind
    when_assigned = set(algorithm_when_outputs(model))   # (their pre(): roles.initial_discretes)
    variables, initial = dict(model.variables), []
    for eq in model.initial_equations:
        r = eq.residual
        sides = r.args if isinstance(r, ir.Op) and r.op == "-" else ()
        for pre, value in (sides, sides[::-1]) if sides else ():
            var = variables.get(pre.name) if isinstance(pre, ir.Pre) else None
            if (var is not None and kind.get(pre.name) == Role.UNKNOWN and var.type != ir.REAL
                    and pre.name not in when_assigned and var.fixed is not True and all(
                        kind.get(n.name) in PARAMETERS for n in ir.walk(value)
                        if isinstance(n, (ir.Ref, ir.Pre, ir.Der)))):
                variables[pre.name] = dataclasses.replace(var, start=value)
                break
        else:
            initial.append(eq)
    return dataclasses.replace(model, variables=variables, initial_equations=initial)


def plan(model: ir.FlatModel, roles: Roles, what: str, pre_as_value,
         reduced_states: list | None = None) -> Plan:
    """The initialization problem of `model` (see the module's description).  pre_as_value:
    the rewriting of an equation for it (pre(v) is v for a discrete variable an initial
    equation gives); reduced_states: the states, when index reduction chose them (for the
    messages).  Raises ModelError for an ill-posed problem, naming its equations and
    unknowns, and for a fixed start value it cannot honour."""
    kind = roles.kind
    accounts, candidates = [], []        # candidates: (name, start) of fixed non-states
    for name, var in model.variables.items():
        k = kind.get(name)
        if k in ALL_PARAMETERS or var.fixed is not True:
            continue
        start = _start_of(var)
        if k == Role.STATE:
            accounts.append(Account(name, start, STATE))
        elif k == Role.INPUT:
            accounts.append(Account(name, start, INPUT))
        elif k == Role.DISCRETE or var.type != ir.REAL or var.variability == "discrete":
            accounts.append(Account(name, start, PRE))
        else:
            candidates.append((name, start))
    params = [n for n, k in kind.items() if k == Role.INITIAL_PARAMETER]
    discretes = list(roles.initial_discretes)
    skipped = {id(eq) for n, eq in algorithm_when_outputs(model).items() if n in discretes}
    equations = [pre_as_value(eq, discretes) for eq in model.equations if id(eq) not in skipped]
    initial = [pre_as_value(eq, discretes) for eq in model.initial_equations]
    for n in params:             # MLS 8.6: solved from its binding, if it has one
        var = model.variables[n]
        if var.binding is not None:
            initial.append(_equation(n, var.binding, var, "binding of a parameter computed "
                                     "by the initialization"))
    free = [s for s in roles.states if model.variables[s].fixed is not True]
    unknowns = ([n for n, k in kind.items() if k in (Role.UNKNOWN, Role.DERIVATIVE)]
                + free + [d for d in discretes if kind.get(d) != Role.UNKNOWN] + params)
    # what a when-clause on initial() assigns, which its initial equation gives (pre(v) stays
    # v.start where that is fixed)
    unknowns += [v for v in dict.fromkeys(model.initial_when_targets)
                 if v not in unknowns and kind.get(v) != Role.UNKNOWN]
    fixed = [_equation(n, start, model.variables[n], "fixed start value")
             for n, start in candidates]
    defaults = [_equation(s, _start_of(model.variables[s]), model.variables[s],
                          "start value of a state without fixed = true")
                for s in free]
    rows = equations + initial + fixed + defaults
    unknown_set = set(unknowns)
    incidences = [incidence(eq.residual, unknown_set, model.arrays) for eq in rows]
    order = {v: k for k, v in enumerate(unknowns)}
    match: dict = {}
    kept = []
    for e in range(len(rows)):
        found, _, _ = augment(e, incidences, match, order)
        kept.append(found)
    n_model, n_initial = len(equations), len(initial)
    bad = [rows[e] for e in range(n_model + n_initial) if not kept[e]]
    left = [v for v in unknowns if v not in match]
    if bad or left:
        fixed_states = sorted({n.name for eq in bad for n in ir.walk(eq.residual)
                               if isinstance(n, (ir.Ref, ir.Pre)) and kind.get(n.name) in (Role.STATE, Role.DISCRETE)
                               and model.variables[n.name].fixed is True})
        raise ModelError(_ill_posed(what, bad, left, free, fixed_states))
    states_text = ", ".join(reduced_states or roles.states) or "none"
    start_checks, used_fixed = [], []
    for k, (name, start) in enumerate(candidates):
        if kept[n_model + n_initial + k]:
            accounts.append(Account(name, start, EQUATION, equation=fixed[k]))
            used_fixed.append(fixed[k])
        else:
            accounts.append(Account(name, start, CHECKED))
            why = (f"it is not a state after index reduction (the states are {states_text})"
                   if reduced_states is not None else
                   f"the other initial conditions determine it (the states are {states_text})")
            start_checks.append((name, start, why))
    accounts.sort(key=lambda a: list(model.variables).index(a.name))
    base = n_model + n_initial + len(fixed)
    solved = [s for k, s in enumerate(free) if not kept[base + k]]
    at_start = [defaults[k] for k, s in enumerate(free) if kept[base + k]]
    result = Plan(None, [], solved, discretes, start_checks, accounts, what, parameters=params)
    if not model.initial_equations and not used_fixed and not params:
        result.free_states = []
        return result
    result.equations = equations + initial + used_fixed + at_start
    result.unknowns = unknowns
    result.what = (f"the initialization problem of {what} (states without fixed=true: "
                   f"{', '.join(free) or 'none'}"
                   + (f"; discrete variables given by initial equations: {', '.join(discretes)}"
                      if discretes else "")
                   + (f"; parameters with fixed = false: {', '.join(params)}" if params else "")
                   + ")")
    if at_start:
        result.warnings.append(
            f"{what}: the initial equations and fixed start values do not determine "
            f"{', '.join(s for s, eq in zip(free, defaults) if eq in at_start)}: "
            "they start at their start values (MLS 8.6 lets a tool add initial equations "
            "so that the problem is nonsingular, with a diagnostic; give them fixed = true "
            "or an initial equation to say so)")
    for n in params:
        var = model.variables[n]
        if var.fixed is False and var.binding is not None:
            result.warnings.append(
                f"{var.location}: parameter {n} has fixed = false and a binding: it is solved "
                "from its binding during the initialization (MLS 8.6 recommends this "
                "diagnostic)")
    return result


def _ill_posed(what: str, bad: list, left: list, free: list, fixed_states: list) -> str:
    n_eq = "equations" if len(bad) != 1 else "equation"
    message = f"the initialization problem of {what} (MLS 8.6) is ill-posed"
    if bad:
        message += (f": {len(bad)} {n_eq} with no unknown left to determine (one too many, or "
                    "a variable determined twice):\n" + "\n".join(
                        f"    {eq.location}: {eq.text}" for eq in bad[:12]))
    if left:
        message += ("\n  Unknowns that no equation is left to determine: "
                    + ", ".join(left[:12]) + (f", ... ({len(left)} in all)" if len(left) > 12
                                              else ""))
    message += f"\n  (states without fixed = true, solved for: {', '.join(free) or 'none'})"
    for name in fixed_states:
        message += (f"\n  {name} has fixed = true: its start value is its initial value (or "
                    "its pre() value, of a discrete variable: MLS 8.6), another initial equation "
                    "of it is one too many")
    return message


def check_accounts(model: ir.FlatModel, roles: Roles, result: Plan, init_steps,
                   guesses: list):
    """The guard, on what the code generator is given: every fixed = true start value of a
    non-parameter of the flat model is accounted for, and as its account says - a state's
    start value is its initial value (a state not solved for by the initialization, its start
    a constant or a computed start value), an initial equation is among the equations the
    initialization solves, a redundant one is checked, a discrete-time variable's start value
    is its pre() (constant or computed), an input's its value.  Raises ModelError naming each
    fixed start that is not: one the exporter would otherwise drop (MLS 8.6)."""
    accounts = {a.name: a for a in result.accounts}
    solved = []
    for step in leaves(init_steps or []):
        solved += ([step.equation] if hasattr(step, "equation") else
                   step.residuals + [a.equation for a in step.inner])
    solved_ids = {id(eq) for eq in solved}
    computed = {n for n, _ in guesses}
    checked = {n for n, _, _ in result.start_checks}
    free = set(result.free_states)
    problems = []
    for name, var in model.variables.items():
        kind = roles.kind.get(name)
        if var.fixed is not True or kind in ALL_PARAMETERS:
            continue
        account = accounts.get(name)
        start_known = var.start is None or isinstance(var.start, ir.Const) or name in computed
        if account is None:
            ok = False
        elif account.how == STATE:
            ok = kind == Role.STATE and name not in free and start_known
        elif account.how == EQUATION:
            ok = account.equation is not None and id(account.equation) in solved_ids
        elif account.how == CHECKED:
            ok = name in checked
        elif account.how == PRE:
            ok = kind in (Role.DISCRETE, Role.UNKNOWN) and start_known
        else:
            ok = kind == Role.INPUT
        if not ok:
            problems.append(name)
    if problems:
        raise ModelError(f"{model.name}: the fixed start values of {', '.join(problems)} are "
                         "not honoured by the initialization the exporter generates (MLS 8.6 "
                         "makes each an initial equation); it refuses the model rather than "
                         "drop them")
