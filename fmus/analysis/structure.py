"""Structural analysis: which variable each equation determines, and in which order.

`classify(model)` sorts the variables of a flat model into knowns and unknowns;
`sort_equations(...)` matches equations to unknowns (augmenting paths) and orders them into
blocks (Tarjan's strongly connected components = block-lower-triangular form).
Raises ModelError for an unbalanced system and StructurallySingular for a singular one,
naming the variables and equations involved (a constraint between states, index > 1, is one
cause: `index_reduction` takes those models).
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from enum import StrEnum

from .. import ir
from ..errors import ModelError

_MAX_LISTED = 12


class Role(StrEnum):
    """What a variable is.  The values are the letters model.c's kind strings and the runtime
    use (runtime/model.h; fmi2_api.c checks each fmi2Set* call against them)."""
    CONSTANT = "k"
    PARAMETER = "p"               # set by its value: tunable
    CALCULATED_PARAMETER = "c"    # bound to an expression of other parameters
    INITIAL_PARAMETER = "f"       # fixed = false: an unknown of initialization (MLS 8.6)
    INPUT = "i"
    STATE = "s"                   # appears under der()
    DERIVATIVE = "d"              # a state's derivative, named 'der(x)'
    DISCRETE = "x"                # assigned in when-clauses (its pre() is kept)
    UNKNOWN = "u"                 # computed by the equations
    # In the FMU's value-reference slots an unknown is an output or a local, and a parameter
    # with fixed = false a calculated parameter:
    OUTPUT = "o"
    LOCAL = "l"


PARAMETERS = (Role.PARAMETER, Role.CALCULATED_PARAMETER, Role.CONSTANT)   # known before the run
# ... and with them the parameters the initialization computes (fixed = false)
ALL_PARAMETERS = PARAMETERS + (Role.INITIAL_PARAMETER,)


@dataclass
class Roles:
    """What each variable is: kind maps each flat name (and 'der(x)' of each state) to its Role."""
    kind: dict
    states: list
    derivative_of: dict = field(default_factory=dict)   # 'der(x)' -> 'x'
    # discrete variables an initial equation determines (`count = 0`), unknowns of initialization
    initial_discretes: list = field(default_factory=list)
    # states the initialization problem solves for (None: not yet planned; the states without
    # fixed = true when the model has initial equations)
    free_states: list | None = None


@dataclass
class Block:
    """Equations solved together for the same number of unknowns, in evaluation order."""
    equations: list   # ir.Equation
    unknowns: list    # variable names (unknowns matched to the equations, in the same order)


class StructurallySingular(ModelError):
    """A balanced system without a complete matching of equations to unknowns."""


def derivative_name(variable: str) -> str:
    """The name of the derivative: 'x' -> 'der(x)'; of a derivative, in FMI's notation for
    higher derivatives: 'der(x)' -> 'der(x,2)', 'der(x,2)' -> 'der(x,3)'."""
    higher = re.fullmatch(r"der\((.+?)(?:,(\d+))?\)", variable)
    if higher:
        return f"der({higher.group(1)},{int(higher.group(2) or 1) + 1})"
    return f"der({variable})"


def classify(model: ir.FlatModel) -> Roles:
    """Roles of the variables: states are those under der(), discrete ones are those
    assigned in when-clauses, and every other non-parameter, non-input is an unknown."""
    states = []
    for eq in model.equations + model.initial_equations:
        for node in ir.walk(eq.residual):
            if isinstance(node, ir.Der) and node.name not in states:
                states.append(node.name)
    for cond in model.when_conditions:
        for node in ir.walk(cond):
            if isinstance(node, ir.Der):
                raise ModelError(f"der({node.name}) in a when-condition is not supported")
    assigned = {}
    for clause in model.when_clauses:
        for _, actions in clause.branches:
            for action in actions:   # reinit (of a state: rumoca checks) and terminate too
                if isinstance(action, tuple):
                    assigned.setdefault(action[0], clause.location)
    kind = {}
    for name, var in model.variables.items():
        if var.variability == "constant":
            kind[name] = Role.CONSTANT
        elif var.variability == "parameter" and var.fixed is False:
            kind[name] = Role.INITIAL_PARAMETER
        elif var.variability == "parameter":
            kind[name] = Role.CALCULATED_PARAMETER if var.binding is not None else Role.PARAMETER
        elif var.causality == "input":
            kind[name] = Role.INPUT
        elif name in states:
            kind[name] = Role.STATE
        elif name in assigned:
            kind[name] = Role.DISCRETE
        else:
            kind[name] = Role.UNKNOWN
    # A parameter bound to one computed by the initialization is computed with it.
    spread = True
    while spread:
        spread = False
        for name, var in model.variables.items():
            if kind[name] == Role.CALCULATED_PARAMETER and any(
                    isinstance(n, ir.Ref) and kind.get(n.name) == Role.INITIAL_PARAMETER for n in ir.walk(var.binding)):
                kind[name], spread = Role.INITIAL_PARAMETER, True
    for name in states:
        var = model.variables.get(name)
        if var is None or var.type != ir.REAL or kind[name] != Role.STATE:
            where = var.location if var else ""
            raise ModelError(f"{where}: der({name}): only a continuous Real variable can be "
                             f"differentiated ({name} is {var.variability if var else 'unknown'})")
    for name, where in assigned.items():
        if kind.get(name) not in (Role.DISCRETE,):
            raise ModelError(f"{where}: when-equation assigns {name}, which is a "
                             f"{'state' if kind.get(name) == 's' else model.variables[name].variability} variable")
    roles = Roles(kind=kind, states=states,
                  initial_discretes=_initially_determined(model, kind))
    for s in states:
        roles.kind[derivative_name(s)] = Role.DERIVATIVE
        roles.derivative_of[derivative_name(s)] = s
    return roles


def _initially_determined(model: ir.FlatModel, kind: dict) -> list:
    """The discrete variables (assigned in when-clauses, or only in the when-statements of an
    algorithm) that an initial equation of the form `v = expr` (or `pre(v) = expr`, either
    side) determines, unless their start is fixed."""
    discrete = {n for n, k in kind.items() if k == Role.DISCRETE} | set(algorithm_when_outputs(model))
    found = []
    for eq in model.initial_equations:
        r = eq.residual
        if not (isinstance(r, ir.Op) and r.op == "-"):
            continue
        for side in r.args:
            if isinstance(side, (ir.Ref, ir.Pre)) and side.name in discrete \
                    and model.variables[side.name].fixed is not True:
                if side.name not in found:
                    found.append(side.name)
                break
    return found


def incidence(e, unknowns: set, arrays: dict) -> set:
    """The unknowns an expression references (der(x) as 'der(x)'; whole arrays as all
    their elements)."""
    found = set()
    for node in ir.walk(e):
        if isinstance(node, ir.Ref):
            if node.name in unknowns:
                found.add(node.name)
        elif isinstance(node, ir.Der):
            found.add(derivative_name(node.name))
        elif isinstance(node, (ir.ArrayArg, ir.Element)) and node.base in arrays:
            found.update(n for n in arrays[node.base][1] if n in unknowns)
    return found & unknowns


def sort_equations(equations: list, unknowns: list, arrays: dict, states: list,
                   what: str = "the model") -> list:
    """Matches each equation to one unknown and returns the blocks in evaluation order.
    Raises ModelError if the system is unbalanced or structurally singular."""
    unknown_set = set(unknowns)
    if len(equations) != len(unknowns):
        _unbalanced(equations, unknowns, arrays, what)
    incidences = [incidence(eq.residual, unknown_set, arrays) for eq in equations]
    match_of_var = maximum_matching(incidences, unknowns)
    if len(match_of_var) < len(unknowns):
        _singular(equations, unknowns, incidences, match_of_var, arrays, states, what)
    var_of_eq = {e: v for v, e in match_of_var.items()}
    # Equation e depends on equation e' when it uses the unknown e' determines.
    successors = [[match_of_var[v] for v in sorted(incidences[e]) if v != var_of_eq[e]]
                  for e in range(len(equations))]
    return [Block([equations[e] for e in component], [var_of_eq[e] for e in component])
            for component in strongly_connected(successors)]


def maximum_matching(incidences: list, unknowns: list) -> dict:
    """Maximum bipartite matching (augmenting paths, iterative DFS): {unknown: equation}."""
    match_of_var: dict = {}
    order = {v: k for k, v in enumerate(unknowns)}
    for start in range(len(incidences)):
        # Cheap pass first: an unmatched unknown of this equation.
        free = [v for v in incidences[start] if v not in match_of_var]
        if free:
            match_of_var[min(free, key=order.get)] = start
            continue
        augment(start, incidences, match_of_var, order)
    return match_of_var


def augment(start: int, incidences: list, match_of_var: dict, order: dict) -> tuple:
    """Looks for an augmenting path from the unmatched equation `start` (depth first, unknowns
    in `order`) and, if there is one, flips it in match_of_var.  Returns (found, equations
    visited, unknowns visited): when no path exists, the visited equations are a set that
    determines only the visited unknowns (what Pantelides' algorithm differentiates)."""
    parent = {}           # unknown -> equation that reached it
    stack = [start]
    seen_eq = {start}
    found = None
    while stack and found is None:
        e = stack.pop()
        for v in sorted(incidences[e], key=order.get):
            if v in parent:
                continue
            parent[v] = e
            if v not in match_of_var:
                found = v
                break
            nxt = match_of_var[v]
            if nxt not in seen_eq:
                seen_eq.add(nxt)
                stack.append(nxt)
    if found is None:
        return False, seen_eq, set(parent)
    v = found
    var_of_eq = {eq: var for var, eq in match_of_var.items()}
    while True:                          # flip the augmenting path
        e = parent[v]
        previous = var_of_eq.get(e)
        match_of_var[v] = e
        if e == start:
            break
        v = previous
    return True, seen_eq, set(parent)


def strongly_connected(successors: list) -> list:
    """Tarjan's algorithm, iterative.  Returns components in dependency order (a component
    comes after every component it depends on)."""
    index_of, low, on_stack = {}, {}, set()
    stack, components, counter = [], [], 0
    for root in range(len(successors)):
        if root in index_of:
            continue
        work = [(root, 0)]
        while work:
            node, child = work.pop()
            if child == 0:
                index_of[node] = low[node] = counter
                counter += 1
                stack.append(node)
                on_stack.add(node)
            recurse = False
            for k in range(child, len(successors[node])):
                nxt = successors[node][k]
                if nxt not in index_of:
                    work.append((node, k + 1))
                    work.append((nxt, 0))
                    recurse = True
                    break
                if nxt in on_stack:
                    low[node] = min(low[node], index_of[nxt])
            if recurse:
                continue
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == index_of[node]:
                component = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    component.append(w)
                    if w == node:
                        break
                components.append(sorted(component))
    return components


# ---- diagnostics -----------------------------------------------------------------------------

def _listing(items) -> str:
    items = list(items)
    shown = ", ".join(items[:_MAX_LISTED])
    return shown + (f", ... ({len(items)} in all)" if len(items) > _MAX_LISTED else "")


def _equation_listing(equations) -> str:
    lines = [f"    {eq.location}: {eq.text}" for eq in equations[:_MAX_LISTED]]
    if len(equations) > _MAX_LISTED:
        lines.append(f"    ... ({len(equations)} in all)")
    return "\n".join(lines)


def _unbalanced(equations, unknowns, arrays, what):
    unknown_set = set(unknowns)
    incidences = [incidence(eq.residual, unknown_set, arrays) for eq in equations]
    match_of_var = maximum_matching(incidences, unknowns)
    matched_eqs = set(match_of_var.values())
    message = (f"{what} is not balanced: {len(equations)} equations for {len(unknowns)} "
               "unknowns.")
    left = [v for v in unknowns if v not in match_of_var]
    if left:
        message += f"\n  Unknowns that no equation is left to determine: {_listing(left)}"
    extra = [eq for e, eq in enumerate(equations) if e not in matched_eqs]
    if extra:
        message += ("\n  Equations with no unknown left to determine (one too many, or a "
                    f"variable determined twice):\n{_equation_listing(extra)}")
    raise ModelError(message)


def _singular(equations, unknowns, incidences, match_of_var, arrays, states, what):
    raise StructurallySingular(singular_message(equations, unknowns, incidences, match_of_var,
                                                f"{what} is structurally singular."))


def singular_message(equations, unknowns, incidences, match_of_var, headline) -> str:
    """headline, then the equations that over-determine their unknowns and the unknowns that
    no equation is left to determine (the two ends of the Dulmage-Mendelsohn decomposition of
    a maximum matching)."""
    var_of_eq = {e: v for v, e in match_of_var.items()}
    unmatched_eqs = [e for e in range(len(equations)) if e not in var_of_eq]
    unmatched_vars = [v for v in unknowns if v not in match_of_var]
    # Equations reachable from an unmatched equation along alternating paths over-determine
    # the unknowns they contain.
    over, frontier = set(unmatched_eqs), list(unmatched_eqs)
    while frontier:
        e = frontier.pop()
        for v in incidences[e]:
            nxt = match_of_var.get(v)
            if nxt is not None and nxt not in over:
                over.add(nxt)
                frontier.append(nxt)
    over_eqs = [equations[e] for e in sorted(over)]
    over_vars = sorted({v for e in over for v in incidences[e]})
    message = headline
    if over_eqs:
        message += (f"\n  These {len(over_eqs)} equations determine only {len(over_vars)} "
                    f"unknowns ({_listing(over_vars) or 'none'}):\n{_equation_listing(over_eqs)}")
    if unmatched_vars:
        # Unknowns reachable from an unmatched one along alternating paths share the
        # equations that are left.
        under, frontier = set(unmatched_vars), list(unmatched_vars)
        users = {}
        for e, found in enumerate(incidences):
            for v in found:
                users.setdefault(v, []).append(e)
        while frontier:
            v = frontier.pop()
            for e in users.get(v, []):
                other = var_of_eq.get(e)
                if other is not None and other not in under:
                    under.add(other)
                    frontier.append(other)
        message += f"\n  Unknowns no equation is left to determine: {_listing(unmatched_vars)}"
        shared = [v for v in unknowns if v in under and v not in unmatched_vars]
        if shared:
            message += (f"\n  (they share their equations with {_listing(shared)}, which "
                        "together have fewer equations than unknowns)")
    return message


def algorithm_when_outputs(model: ir.FlatModel) -> dict:
    """The discrete variables that an algorithm section assigns only inside its
    when-statements, by name, with the section's equation for them (`v = f(pre(v), ...)`).
    While the initialization is solved no when-statement fires (one whose condition reads
    initial() fires in the event iteration that ends it, as a when-equation's does), so that
    equation says v = pre(v): an initial equation for v then gives v and pre(v) alike."""
    found = {}
    for eq in model.equations:
        r = eq.residual
        if not (isinstance(r, ir.Op) and r.op == "-" and isinstance(r.args[0], ir.Ref)
                and isinstance(r.args[1], ir.FunctionCall) and eq.text.endswith("(algorithm)")):
            continue
        call = r.args[1]
        fn = model.functions.get(call.name)
        name = r.args[0].name
        if fn is None or call.output >= len(fn.outputs) or call.args[call.output] != ir.Pre(name):
            continue
        local = fn.outputs[call.output].name
        if not _assigned_outside_when(fn.body[len(fn.outputs):], local):
            found[name] = eq
    return found


def _assigned_outside_when(statements: list, local: str) -> bool:
    for st in statements:
        if st.kind == "when":
            continue
        if st.kind == "assign":
            target = st.target
            if getattr(target, "name", None) == local:
                return True
        elif st.kind == "call":
            if any(t is not None and t.name == local for t in st.target):
                return True
        if _assigned_outside_when(st.body, local) or _assigned_outside_when(st.otherwise, local):
            return True
        if any(_assigned_outside_when(body, local) for _, body in st.branches):
            return True
    return False
