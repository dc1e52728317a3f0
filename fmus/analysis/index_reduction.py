"""Index reduction: Pantelides' algorithm and the dummy derivative method.

A model whose equations constrain its states (two inertias joined rigidly, a gear between
inertias, a pendulum in Cartesian coordinates) has no complete matching of its equations to
its unknowns while the states count as known: its index is above 1.  `reduce(model, roles)`

1. checks that the model is structurally regular at all: a matching must exist when a variable
   and its derivatives count as one.  Otherwise no differentiation helps, and the error names
   the over- and the under-determined part;
2. differentiates the equations that Pantelides' algorithm (1988) finds, symbolically
   (`differentiate.py`), until the highest derivatives can be matched;
3. selects dummy derivatives (Mattsson and Soederlind 1993): at each level of differentiation,
   as many derivatives as there are differentiated equations become algebraic unknowns.  They
   are picked by the state priority below, among those that keep the Jacobian of these
   equations with respect to them nonsingular at the start values.  A variable whose derivative
   is not a dummy is a state;
4. returns the reduced model: the original and the differentiated equations, the dummy
   derivatives as algebraic variables - index 1, with the constraints and their derivatives
   holding at every instant (no drift), in initialization too.

State priority (high: kept as a state): stateSelect (always > prefer > default > avoid >
never); then a state of the model as written over a variable that only the differentiation
made a candidate (the speed w over der(phi)); then a variable with a fixed start value; then
the earlier declaration.

The selection is static.  Where its Jacobian depends on the solution (the pendulum: the states
x, vx are singular where the rod is horizontal), the generated code checks it at every
evaluation and stops with an error where another choice would be better conditioned by a
factor of more than 10 - where a dynamic state selection would switch - instead of going on
with a solution that loses accuracy or jumps to another branch.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from .. import ir
from ..backend.units import derivative_unit
from ..errors import ModelError
from .differentiate import NotDifferentiable, derivative, is_zero, partial
from .solve import explicit_solution
from .structure import Role, Roles, augment, derivative_name, incidence, maximum_matching, singular_message

_STATE_SELECT_RANK = {"never": 0, "avoid": 1, "default": 2, "prefer": 3, "always": 4}
# A differentiation order beyond this is a sign of a model error, not of a high index.
_MAX_ORDER = 8


@dataclass
class SelectionCheck:
    """A level of the dummy derivative selection whose Jacobian depends on the solution, for
    the run-time check: jacobian[r][c] is d equations[r] / d columns[c]; the first
    len(equations) columns are the dummy derivatives chosen (of which the first `fixed`, not
    derivatives of states as written, are not weighed against others), the rest alternatives;
    candidates[c] is the variable whose derivative columns[c] is (a state unless it is a
    dummy); scales[c] the column's nominal value."""
    level: int
    equations: list
    columns: list
    fixed: int
    candidates: list
    jacobian: list
    scales: list


@dataclass
class Reduction:
    """The index-1 model and what the reduction did, for the generated code and messages."""
    model: ir.FlatModel
    states: list
    dummy_derivatives: list
    differentiated: list          # (ir.Equation as written, number of differentiations)
    start_checks: list            # (dummy state, its fixed start expression)
    selection_checks: list        # SelectionCheck
    warnings: list = field(default_factory=list)

    def summary(self) -> list:
        """Lines that say what the reduction did (for the generated code's header)."""
        lines = ["Index reduction (Pantelides; dummy derivatives of Mattsson and Soederlind):"]
        for eq, times in self.differentiated:
            lines.append(f"  differentiated {times}x: {eq.location}: {eq.text}")
        lines.append(f"  states: {', '.join(self.states)}")
        lines.append(f"  dummy derivatives: {', '.join(self.dummy_derivatives)}")
        return lines


def reduce(model: ir.FlatModel, roles: Roles, what: str) -> Reduction:
    """The index-1 form of a model whose evaluation system is structurally singular.
    Raises ModelError when no index reduction makes it regular (naming the equations and
    variables at fault) or an equation that must be differentiated cannot be."""
    return _Reducer(model, roles, what).run()


def state_select_warnings(model: ir.FlatModel, states) -> list:
    """Messages for the stateSelect attributes that the chosen states do not honour."""
    states = set(states)
    found = []
    for name, var in model.variables.items():
        if var.state_select == "always" and name not in states:
            found.append(f"{var.location}: {name} has stateSelect = StateSelect.always but is "
                         "not a state (the exporter selects states among the variables that "
                         "appear differentiated, in the model or by index reduction, and a "
                         "constraint may leave no room for it)")
        elif var.state_select == "never" and name in states:
            found.append(f"{var.location}: {name} has stateSelect = StateSelect.never but is a "
                         "state: it appears differentiated and no other variable can take its "
                         "place")
    return found


class _Reducer:
    def __init__(self, model: ir.FlatModel, roles: Roles, what: str):
        self.model = model
        self.roles = roles
        self.what = what
        self.kind = roles.kind
        self.arrays = model.arrays
        # Variables of the DAE (continuous Reals; their derivatives join as they are formed),
        # in declaration order: the order of the matching and the last key of the priority.
        self.variables = [n for n, k in roles.kind.items()
                          if k == Role.STATE or (k == Role.UNKNOWN and model.variables[n].type == ir.REAL)]
        self.position = {v: k for k, v in enumerate(self.variables)}
        self.derivative_of = {}       # variable -> its derivative's name
        self.integral_of = {}         # derivative -> the variable it is the derivative of
        self.warnings = []

    # ---- variables and their derivatives ----
    def _derivative(self, name: str) -> str:
        if name not in self.derivative_of:
            d = derivative_name(name)
            self.derivative_of[name] = d
            self.integral_of[d] = name
            self.position[d] = len(self.variables)
            self.variables.append(d)
        return self.derivative_of[name]

    def _time_derivative_of(self, name: str):
        if name == "time":
            return ir.Const(1.0)
        if name in self.position:
            return ir.Ref(self._derivative(name))
        if self.kind.get(name) == Role.INPUT:
            raise NotDifferentiable(f"it contains the input {name}, whose derivative is not "
                                    "known (an FMU has no input derivatives in Model Exchange); "
                                    "compute the constrained motion inside the model")
        return ir.Const(0.0)    # constants, parameters, discrete and piecewise-constant values

    def _as_refs(self, e):
        """e with der(x) written as the variable 'der(x)'."""
        return ir.rewrite(e, lambda node: ir.Ref(derivative_name(node.name))
                          if isinstance(node, ir.Der) else None)

    # ---- the steps ----
    def run(self) -> Reduction:
        self._check_regular()
        self._piecewise_constant()
        for s in self.roles.states:
            self._derivative(s)
        self.equations = [self._as_refs(eq.residual) for eq in self.dae_equations]
        self.incidences = [self._incidence(r) for r in self.equations]
        self.source = [(k, 0) for k in range(len(self.equations))]   # (as written, times)
        self._pantelides()
        dummies, checks = self._select_dummy_derivatives()
        return self._reduced_model(dummies, checks)

    def _piecewise_constant(self):
        """Sets aside the unknowns whose derivative is zero - Integer and Boolean unknowns and
        Reals given by parameters (a gear's ratio = i) - with the equations that give them
        explicitly; the differentiation treats them as constants."""
        equations = list(self.model.equations)
        self.constant_unknowns = {}       # name -> its explicit value
        constant = set()
        progress = True
        while progress:
            progress = False
            for eq in list(equations):
                names = incidence(eq.residual, set(self.kind) | {"time"}, self.arrays)
                changing = {n for n in names
                            if n == "time" or (self.kind.get(n) in (Role.STATE, Role.DERIVATIVE, Role.UNKNOWN,
                                                            Role.INPUT)
                                               and n not in constant)}
                if len(changing) != 1:
                    continue
                (name,) = changing
                var = self.model.variables.get(name)
                if self.kind.get(name) != Role.UNKNOWN or var is None:
                    continue
                # Only knowns and piecewise-constant unknowns besides it: constant too.
                value = explicit_solution(eq, name, self.arrays, var.type)
                if value is None:
                    continue
                self.constant_unknowns[name] = (eq, value)
                constant.add(name)
                equations.remove(eq)
                progress = True
        # Integer and Boolean unknowns given by continuous variables (b = x > 0): constant
        # between events.
        for name, k in self.kind.items():
            var = self.model.variables.get(name)
            if k != Role.UNKNOWN or var is None or var.type == ir.REAL or name in constant:
                continue
            for eq in equations:
                value = explicit_solution(eq, name, self.arrays, var.type)
                if value is not None:
                    self.constant_unknowns[name] = (eq, value)
                    constant.add(name)
                    equations.remove(eq)
                    break
        self.variables = [v for v in self.variables if v not in constant]
        self.position = {v: k for k, v in enumerate(self.variables)}
        self.dae_equations = equations

    def _incidence(self, residual) -> set:
        return incidence(residual, self.position.keys(), self.arrays)

    def _check_regular(self):
        """A matching of the equations to the unknowns, a state and its derivative counting
        as one, exists - or the model is singular, whatever is differentiated."""
        families = [n for n, k in self.kind.items() if k in (Role.STATE, Role.UNKNOWN)]
        family_of = dict(self.roles.derivative_of)        # der(x) -> x
        family_of.update((n, n) for n in families)
        incidences = [{family_of[n] for n in incidence(eq.residual, set(family_of), self.arrays)}
                      for eq in self.model.equations]
        match = maximum_matching(incidences, families)
        if len(match) == len(families):
            return
        raise ModelError(singular_message(
            self.model.equations, families, incidences, match,
            f"{self.what} is structurally singular, and index reduction cannot make it "
            "regular: its equations do not determine its variables even when a variable and "
            "its derivatives count as one."))

    def _differentiate(self, e: int) -> int:
        """Appends the time derivative of equation e; returns its index."""
        as_written, times = self.source[e]
        eq = self.dae_equations[as_written]
        if times + 1 > _MAX_ORDER:
            raise ModelError(f"{eq.location}: {self.what}: index reduction differentiated "
                             f"{eq.text} {_MAX_ORDER} times without making the model regular")
        try:
            result = derivative(self.equations[e], self._time_derivative_of,
                                self.model.functions)
        except NotDifferentiable as exc:
            raise ModelError(f"{eq.location}: {self.what} has index > 1, and index reduction "
                             f"must differentiate the equation {eq.text}, but {exc}") from None
        if is_zero(result):
            raise ModelError(f"{eq.location}: {self.what}: index reduction must differentiate "
                             f"{eq.text}, and its derivative vanishes: the equation constrains "
                             "only parameters and piecewise-constant values")
        self.equations.append(result)
        self.incidences.append(self._incidence(result))
        self.source.append((as_written, times + 1))
        return len(self.equations) - 1

    def _pantelides(self):
        """Pantelides' algorithm: differentiates the equations of every set that determines
        fewer highest derivatives than it has equations, until each equation is matched to a
        highest derivative (or an algebraic variable)."""
        self.derivative_eq = {}        # equation -> its derivative
        self.integral_eq = {}
        incidences = self.incidences

        class Unknowns:                # the current equations' highest derivatives
            def __getitem__(_, e):
                if e in self.derivative_eq:
                    return set()
                return {v for v in incidences[e] if v not in self.derivative_of}

        unknowns = Unknowns()
        match: dict = {}
        for k in range(len(self.equations)):
            e = k
            while True:
                found, eqs, variables = augment(e, unknowns, match, self.position)
                if found:
                    break
                for v in sorted(variables, key=self.position.get):
                    self._derivative(v)
                for equation in sorted(eqs):
                    d = self._differentiate(equation)
                    self.derivative_eq[equation] = d
                    self.integral_eq[d] = equation
                for v in variables:
                    match[self.derivative_of[v]] = self.derivative_eq[match.pop(v)]
                e = self.derivative_eq[e]

    # ---- dummy derivatives ----
    def _priority(self, v: str) -> tuple:
        """How much v should stay a state (higher: more)."""
        var = self.model.variables.get(v)
        if var is None:          # a derivative that only the differentiation introduced
            return (_STATE_SELECT_RANK["default"], False, False, -self.position[v])
        return (_STATE_SELECT_RANK[var.state_select], self.kind.get(v) == Role.STATE,
                var.fixed is True and var.start is not None, -self.position[v])

    def _select_dummy_derivatives(self):
        values = self._start_values()
        rows = [e for e in range(len(self.equations))
                if e not in self.derivative_eq and self.source[e][1] >= 1]
        columns = sorted({v for e in rows for v in self.incidences[e]
                          if v in self.integral_of and v not in self.derivative_of},
                         key=self.position.get)
        dummies, checks, level = [], [], 1
        while rows:
            jacobian = {(r, c): partial(self.equations[r], c, self.model.functions)
                        for r in rows for c in columns if c in self.incidences[r]}
            chosen = self._choose(rows, columns, jacobian, values, level)
            dummies += chosen
            # The run-time check weighs exchanges between variables that are states as written
            # (x for y; not der(x), nor an alias of a flange's speed, for the speed w).
            swappable = [c for c in columns if self.kind.get(self.integral_of[c]) == Role.STATE]
            order = ([c for c in chosen if c not in swappable] +
                     [c for c in chosen if c in swappable] +
                     [c for c in swappable if c not in chosen])
            # Each part of the level that shares no equation and no candidate with the rest is
            # checked alone, and only where its Jacobian depends on the solution: a part whose
            # Jacobian is constant (aliases of one temperature, T = y) is conditioned at run time
            # as when it was chosen, whatever the nominal values of its candidates.
            for part_rows, part_order in _independent_parts(rows, order, jacobian):
                part = [jacobian[(r, c)] for r in part_rows for c in part_order if (r, c) in jacobian]
                depends = set().union(*[self._incidence(x) for x in part
                                        if not isinstance(x, ir.Const)])
                if depends:         # the solution decides how well the choice is conditioned
                    fixed = len([c for c in part_order if c in chosen and c not in swappable])
                    entries = [[jacobian.get((r, c), ir.Const(0.0)) for c in part_order]
                               for r in part_rows]
                    checks.append((level, part_rows, part_order, fixed, entries, depends))
            rows = [self.integral_eq[r] for r in rows
                    if self.source[self.integral_eq[r]][1] >= 1]
            columns = [self.integral_of[c] for c in chosen if self.integral_of[c] in self.integral_of]
            level += 1
        return dummies, checks

    def _choose(self, rows, columns, jacobian, values, level) -> list:
        """The len(rows) columns that become dummy derivatives: the least preferred as states
        first (greedy, which for independence gives the selection of least total priority),
        independent at the start values, or structurally where those do not decide."""
        ordered = sorted(columns, key=lambda c: self._priority(self.integral_of[c]))
        numbers = {}
        try:
            for key, entry in jacobian.items():
                numbers[key] = float(ir.evaluate(entry, values))
            if not all(math.isfinite(x) for x in numbers.values()):
                numbers = None
        except (KeyError, TypeError, ValueError, ZeroDivisionError, OverflowError):
            numbers = None
        if numbers is not None:
            chosen = _independent_numerically(rows, ordered, numbers)
            if len(chosen) == len(rows):
                return chosen
            self.warnings.append(
                f"{self.what}: index reduction, level {level}: the differentiated equations "
                f"are singular at the start values with respect to every choice of dummy "
                f"derivatives among {', '.join(columns)}; chose by structure")
        chosen = _independent_structurally(
            rows, ordered, {key for key, entry in jacobian.items() if not is_zero(entry)})
        if len(chosen) != len(rows):
            eqs = [self.dae_equations[self.source[r][0]] for r in rows]
            raise ModelError(f"{self.what}: index reduction found no dummy derivatives for the "
                             "differentiated equations:\n" +
                             "\n".join(f"    {eq.location}: {eq.text}" for eq in eqs))
        return chosen

    def _start_values(self) -> dict:
        """Values at which the selection's Jacobian is evaluated, an estimate of the initial
        point: parameters; the start values of the states that keep them (fixed, or no initial
        equations); the unknowns that the equations and initial equations give explicitly from
        those, in turn; the start values of the rest (Modelica's default 0 without one)."""
        def value_of(e, values):
            try:
                result = ir.evaluate(e, values)
            except (KeyError, TypeError, ValueError, ZeroDivisionError, OverflowError):
                return None
            return float(result) if math.isfinite(result) else None

        free_states = bool(self.model.initial_equations)
        known = {n: var.binding if var.binding is not None else var.start
                 for n, var in self.model.variables.items()
                 if self.kind[n] in (Role.CONSTANT, Role.PARAMETER, Role.CALCULATED_PARAMETER, Role.DISCRETE)
                 or (self.kind[n] == Role.STATE and not (free_states and var.fixed is not True))}
        values = {"time": 0.0}
        equations = [eq.residual for eq in self.model.equations + self.model.initial_equations]
        progress = True
        while progress:
            progress = False
            for name, e in list(known.items()):
                value = value_of(e, values) if e is not None else None
                if value is not None:
                    values[name] = value
                    del known[name]
                    progress = True
            for residual in list(equations):
                names = _referenced(residual) - set(values)
                if len(names) != 1:
                    continue
                (name,) = names
                var = self.model.variables.get(name)
                solution = (explicit_solution(ir.Equation(residual, None, ""), name, self.arrays,
                                              var.type) if var is not None else None)
                value = value_of(solution, values) if solution is not None else None
                if value is not None:
                    values[name] = value
                    equations.remove(residual)
                    progress = True
        for name, var in self.model.variables.items():
            if name not in values:
                values[name] = (value_of(var.start, values) or 0.0) if var.start is not None else 0.0
        for name in self.integral_of:
            values.setdefault(name, 0.0)
        return values

    def _nominal(self, v: str) -> float:
        while v in self.integral_of:
            v = self.integral_of[v]
        return float(self.model.variables[v].nominal or 1.0)

    # ---- the reduced model ----
    def _reduced_model(self, dummies, checks) -> Reduction:
        dummies_set = set(dummies)
        states = [v for v in self.variables
                  if v in self.derivative_of and self.derivative_of[v] not in dummies_set]
        state_set = set(states)

        def rewrite(e):
            def leaf(node):   # der(x) as the variable 'der(x)', a state's derivative as der()
                if isinstance(node, ir.Der):
                    node = ir.Ref(derivative_name(node.name))
                if isinstance(node, ir.Ref) and self.integral_of.get(node.name) in state_set:
                    return ir.Der(self.integral_of[node.name])
                return node if isinstance(node, ir.Ref) else None
            return ir.rewrite(e, leaf)

        equations = []
        for e, residual in enumerate(self.equations):
            as_written, times = self.source[e]
            eq = self.dae_equations[as_written]
            text = eq.text if times == 0 else (
                f"der({eq.text})" if times == 1 else f"der({eq.text}, {times})")
            equations.append(ir.Equation(rewrite(residual), eq.location, text))
        equations += [eq for eq, _ in self.constant_unknowns.values()]
        variables = dict(self.model.variables)
        for v in self.variables:
            if v in variables or self.integral_of.get(v) in state_set:
                continue           # a model variable, or the derivative of a state
            base, order = v, 0
            while base in self.integral_of:
                base, order = self.integral_of[base], order + 1
            of = self.model.variables[base]
            unit = of.unit
            for _ in range(order):
                unit = derivative_unit(unit) if unit else None
            role = ("a state chosen by index reduction" if v in state_set else
                    "a dummy derivative of index reduction")
            variables[v] = ir.Variable(
                name=v, type=ir.REAL, variability="continuous", causality="local", unit=unit,
                description=f"Derivative of {self.integral_of[v]} ({role})",
                nominal=of.nominal, location=of.location)
        reduced = replace(
            self.model, variables=variables, equations=equations,
            initial_equations=[replace(eq, residual=rewrite(eq.residual))
                               for eq in self.model.initial_equations],
            when_clauses=[replace(c, branches=[(conds, tuple(ir.map_action(x, rewrite) for x in a))
                                               for conds, a in c.branches])
                          for c in self.model.when_clauses])
        start_checks = [(n, self.model.variables[n].start) for n in self.roles.states
                        if n not in state_set and self.model.variables[n].fixed is True
                        and self.model.variables[n].start is not None]
        selection_checks = []
        for level, rows, columns, fixed, entries, _ in checks:
            selection_checks.append(SelectionCheck(
                level, [equations[r] for r in rows], columns, fixed,
                [self.integral_of[c] for c in columns],
                [[rewrite(x) for x in row] for row in entries],
                [self._nominal(c) for c in columns]))
        differentiated = {}
        for as_written, times in self.source:
            if times:
                differentiated[as_written] = max(times, differentiated.get(as_written, 0))
        reduction = Reduction(
            model=reduced, states=states, dummy_derivatives=dummies,
            differentiated=[(self.dae_equations[k], t) for k, t in sorted(differentiated.items())],
            start_checks=start_checks, selection_checks=selection_checks,
            warnings=self.warnings)
        if checks:
            depends = sorted(set().union(*[c[-1] for c in checks]), key=self.position.get)
            reduction.warnings.append(
                f"{self.what}: index reduction chose the states {', '.join(states)} "
                f"statically, and how well that choice is conditioned depends on "
                f"{', '.join(depends)}: "
                "the FMU stops with an error where another choice would be better conditioned "
                "by a factor of more than 10 (where a dynamic state selection would switch); "
                "stateSelect chooses other states")
        reduction.warnings += state_select_warnings(reduced, states)
        return reduction


def _independent_numerically(rows, ordered, numbers) -> list:
    """Greedy: each column in order that is linearly independent of those chosen before."""
    basis = []                 # (pivot row index, reduced column)
    chosen = []
    for c in ordered:
        column = [numbers.get((r, c), 0.0) for r in rows]
        size = max((abs(x) for x in column), default=0.0)
        for pivot, b in basis:
            factor = column[pivot] / b[pivot]
            if factor:
                column = [x - factor * y for x, y in zip(column, b)]
        best = max(range(len(rows)), key=lambda k: abs(column[k]))
        if size > 0 and abs(column[best]) > 1e-10 * size:
            basis.append((best, column))
            chosen.append(c)
            if len(chosen) == len(rows):
                break
    return chosen


def _independent_structurally(rows, ordered, nonzero) -> list:
    """Greedy: each column in order that can be matched to a row along with those before."""
    match: dict = {}               # row -> index of the chosen column
    incidences, chosen = [], []
    order = {r: k for k, r in enumerate(rows)}
    for c in ordered:
        incidences.append({r for r in rows if (r, c) in nonzero})
        trial = dict(match)
        found, _, _ = augment(len(incidences) - 1, incidences, trial, order)
        if found:
            match = trial
            chosen.append(c)
            if len(chosen) == len(rows):
                break
        else:
            incidences[-1] = set()
    return chosen


def _referenced(e) -> set:
    """The names of the variables e reads (der(x) as 'der(x)')."""
    return {n.name if isinstance(n, ir.Ref) else derivative_name(n.name)
            for n in ir.walk(e) if isinstance(n, (ir.Ref, ir.Der))} - {"time"}


def _independent_parts(rows: list, columns: list, jacobian: dict) -> list:
    """[(rows, columns)] of the parts of a level's Jacobian that share no row and no column with
    each other (the connected components of its nonzero entries), each in the given order."""
    parent = {("r", r): ("r", r) for r in rows}
    parent.update({("c", c): ("c", c) for c in columns})

    def root(node):
        while parent[node] != node:
            parent[node] = parent[parent[node]]
            node = parent[node]
        return node
    for (r, c), entry in jacobian.items():
        if c in columns and not is_zero(entry):
            parent[root(("r", r))] = root(("c", c))
    parts: dict = {}
    for r in rows:
        parts.setdefault(root(("r", r)), ([], []))[0].append(r)
    for c in columns:
        parts.setdefault(root(("c", c)), ([], []))[1].append(c)
    return [part for part in parts.values() if part[0]]
