"""The translator's equations: rumoca's equations, for-equations (checked against rumoca's
expansion), when-clauses and assertions into scalar `ir.Equation`s and `ir.WhenClause`s."""
from __future__ import annotations

import dataclasses
import itertools
import math

from .. import ir
from ..errors import ModelError
from . import arrays
from .nodes import (
    Context,
    _both,
    _equation_text,
    _is_string,
    first_span,
    tag,
)


class Equations:
    """Methods of the translator (`translator.Translator`); they use its state and each other."""

    def equations(self, flat_equations: list, loops: list) -> list:
        """The scalar equations of rumoca's flat equations.  Those expanded from for-equations
        are checked against the loop's body expanded here: rumoca 0.10.2 expands
        `for i in 1:n loop der(x[i]) = f(i); end for;` into f(1), f(2) and then 0.0 for
        the other iterations, without a message.  Where they differ, the equations expanded
        from the loop body are used."""
        bodies = {}   # index of a flat equation -> (its for-equation's body, index values)
        for loop in loops:
            template = loop.get("template")
            indices = [b for b in loop["domain"]["binders"]
                       if not b["display_name"].startswith("__array")]   # array equations
            if not template or not indices:
                continue
            ranges = [range(b["lower"], b["upper"] + (1 if b["step"] > 0 else -1), b["step"])
                      for b in indices]
            per_point = loop["equations_per_point"]
            first = loop["first_equation_index"]
            for k, point in enumerate(itertools.product(*ranges)):
                values = dict(zip((b["display_name"] for b in indices), point))
                for j in range(per_point):
                    bodies[first + k * per_point + j] = (template["body"][j], values)
            if first + math.prod(len(r) for r in ranges) * per_point > len(flat_equations):
                self.fail("rumoca's expansion of this for-equation has fewer equations than "
                          "the loop has iterations", Context(
                              where=self.sources.location(loop.get("span"))))
        result = []
        for k, eq in enumerate(flat_equations):
            counts = self.event_counts()
            scalar = self.equation(eq)
            if k in bodies:
                body, values = bodies[k]
                after_flat = self.event_counts()
                self.set_event_counts(counts)
                expanded = self.equation(dict(eq, residual=body), values)
                if [e.residual for e in expanded] == [e.residual for e in scalar]:
                    self.set_event_counts(after_flat)
                else:
                    scalar = expanded
            result += scalar
        return result

    _EVENT_COUNTS = ("n_relations", "n_time_events", "n_samples", "n_delays")

    def event_counts(self) -> tuple:
        """The numbers of event indicators, time events, samples and delays so far (an
        equation translated twice must number its events once)."""
        return tuple(getattr(self, name) for name in self._EVENT_COUNTS)

    def set_event_counts(self, counts: tuple):
        for name, value in zip(self._EVENT_COUNTS, counts):
            setattr(self, name, value)

    def equation(self, eq: dict, binders: dict | None = None) -> list:
        where = self.sources.location(first_span(eq["residual"]))
        ctx = Context(where=where, binders=binders)
        kind, body = tag(eq["residual"])
        if kind == "Binary" and body["op"] == "Sub" and tag(body["lhs"])[0] == "Tuple":
            return self.outputs_equation(body, ctx, eq["residual"])
        value = self.value(eq["residual"], ctx)
        residuals = value.items if isinstance(value, arrays.Array) else (value,)
        if len(residuals) != eq.get("scalar_count", 1):
            self.unsupported("an array equation whose size rumoca and the exporter disagree "
                             f"on ({eq.get('scalar_count', 1)} and {len(residuals)})", ctx)
        return [ir.Equation(r, where, _equation_text(r)) for r in residuals]

    def outputs_equation(self, body, ctx, node) -> list:
        """`(a, b) = f(x)`: one equation per output given a target (`(a, ) = f(x)` skips b)."""
        kind, call = tag(body["rhs"])
        if kind != "FunctionCall":
            self.fail("(...) = ... needs a function call on the right", ctx, node)
        fn, args = self.call_arguments(call, ctx, node)
        targets = tag(body["lhs"])[1]["elements"]
        if len(targets) > len(fn.outputs):
            self.fail(f"{fn.name} has {len(fn.outputs)} outputs, not {len(targets)}", ctx, node)
        result = []
        for k, target in enumerate(targets):
            if tag(target)[0] == "Empty":
                continue
            residual = self.shaped(ctx, node, arrays.elementwise, lambda a, b: ir.Op("-", (a, b)),
                                   self.value(target, ctx), self.call_value(fn, args, k, ctx, node))
            for r in residual.items if isinstance(residual, arrays.Array) else (residual,):
                result.append(ir.Equation(r, ctx.where, _equation_text(r)))
        return result

    def active_at_initialization(self, whens: list, conditions: list):
        """The when-clauses whose first branch's condition reads initial(), whose equations
        are active during the initialization (MLS 8.6): ([(target, its initial equation)],
        the branch's condition numbers).  So the initialization solves them with the rest,
        in order: the MSL's CombiTimeTable computes its next event by a when {time >=
        pre(nextTimeEvent), initial()} before its value is read, and the table's C code
        reads out of bounds where the value is read first.  A clause with reinit() or
        terminate() in that branch, or one that reads pre() of what it assigns without that
        variable's start being fixed (pre(v) is then v itself at the initialization), fires
        when the initialization ends instead, as before."""
        targets, initialized = [], set()
        for clause in whens:
            indices, actions = clause.branches[0]
            if not any(isinstance(n, ir.Phase) and n.name == "initial"
                       for c in indices for n in ir.walk(conditions[c])):
                continue
            if not actions or not all(isinstance(a, tuple) for a in actions):
                continue
            assigned = {target for target, _ in actions}
            if any(isinstance(n, ir.Pre) and n.name in assigned
                   and self.variables[n.name].fixed is not True
                   for _, value in actions for n in ir.walk(value)):
                continue
            for target, value in actions:
                targets.append((target, ir.Equation(
                    ir.Op("-", (ir.Ref(target), value)), clause.location,
                    f"{target} = {ir.format_expr(value)} (a when-clause on initial(), active "
                    "during the initialization)")))
            initialized |= set(indices)
        return targets, frozenset(initialized)

    def when_clause(self, chain: dict, conditions: list) -> ir.WhenClause:
        branches = []
        where = None
        for branch in [chain["first"]] + list(chain.get("else_when", [])):
            ctx = Context(where=self.sources.location(first_span(branch["condition"])))
            where = where or ctx.where
            cond_nodes = branch["condition"]
            kind, body = tag(cond_nodes)
            nodes = body["elements"] if kind == "Array" else [cond_nodes]
            indices = []
            for node in nodes:
                conditions.append(self.expr(node, ctx))
                indices.append(len(conditions) - 1)
            at_initial = (len(indices) == 1 and isinstance(conditions[indices[0]], ir.Phase)
                          and conditions[indices[0]].name == "initial")
            actions = []
            for item in branch["equations"]:
                if at_initial and tag(item)[0] == "Assert":
                    # fires once, at the initialization: an assertion of the initial equations
                    self.initial_when_assertions.append(self.assertion(tag(item)[1], True))
                    continue
                actions += self.when_actions(item, ctx, None)
            branches.append((tuple(indices), tuple(actions)))
        return ir.WhenClause(branches, where)

    def assertion(self, node: dict, initial: bool) -> ir.Assertion:
        """assert(condition, message, level): the condition without events (it is checked
        wherever the model is evaluated, and fails the integrator's step that violates it);
        a message that is not a String constant (String(x) of a variable) is replaced by the
        condition's text."""
        ctx = Context(where=self.sources.location(node.get("span") or first_span(node)),
                       no_event=True)
        condition, text, warning = self.assert_arguments(node, ctx)
        return ir.Assertion(condition, text, warning, initial, ctx.where)

    def assert_arguments(self, node: dict, ctx) -> tuple:
        """(condition, message, whether the level is AssertionLevel.warning) of assert(); a
        message that is not a String constant is the condition's text."""
        condition = self.expr(node["condition"], ctx)
        try:
            message = self.value(node["message"], ctx)
        except ModelError:
            message = None
        text = message.value if _is_string(message) else f"{ir.format_expr(condition)} is false"
        level = node.get("level")
        warning = level is not None and self.known(self.expr(level, ctx), ctx, node,
                                                   "the level of assert()") == 1
        return condition, text, warning

    def when_actions(self, item, ctx, guard) -> list:
        """The actions of one equation in a when-clause (ir.WhenClause), done where `guard`
        holds (inside if-equations; None: always)."""
        kind, body = tag(item)
        if kind == "Assign":
            target = body["target"]
            if target not in self.variables:
                self.unsupported(f"when-equation assigning {target} (not a scalar variable)",
                                 ctx, item)
            value = self.expr(body["value"], ctx)
            if guard is not None:
                value = ir.If(((guard, value),), ir.Pre(target))
            return [(target, value)]
        if kind == "Reinit":
            state = body["state"]
            var = self.variables.get(state)
            if var is None or var.type != ir.REAL:
                self.fail(f"reinit({state}, ...): {state} is not a Real variable", ctx, item)
            return [ir.Reinit(state, self.expr(body["value"], ctx), guard)]
        if kind == "Terminate":
            message = body["message"]
            if not isinstance(message, str):
                value = self.value(message, ctx)
                if not _is_string(value):
                    self.fail("terminate() needs a String message", ctx, item)
                message = value.value
            self.terminate_messages.append(message)
            return [ir.Terminate(message, len(self.terminate_messages) - 1, guard)]
        if kind == "Conditional":
            return self.when_conditional(body, ctx, guard)
        self.unsupported(f"'{kind}' in a when-equation (assignments v = expr, reinit, terminate "
                         "and if-equations of them)", ctx, item)

    def when_conditional(self, body, ctx, guard) -> list:
        """An if-equation in a when-clause: an assignment becomes an if-expression over the
        branches (pre(v), the value kept, where a branch does not assign v); reinit and
        terminate are guarded by their branch's condition."""
        branches = [(self.expr(c, ctx), equations) for c, equations in body["branches"]]
        branches.append((None, body.get("else_branch") or []))
        actions, values, earlier = [], {}, None
        for condition, equations in branches:
            # this branch is taken: its condition holds and no earlier one does
            taken = condition if earlier is None else (
                ir.Op("not", (earlier,)) if condition is None
                else ir.Op("and", (ir.Op("not", (earlier,)), condition)))
            earlier = condition if earlier is None else (
                earlier if condition is None else ir.Op("or", (earlier, condition)))
            for equation in equations:
                for action in self.when_actions(equation, ctx, None):
                    if isinstance(action, tuple):
                        if action[0] not in values:
                            values[action[0]] = {}
                            actions.append(action[0])
                        values[action[0]][condition] = action[1]
                    else:
                        inner = _both(taken, action.condition)
                        actions.append(dataclasses.replace(action, condition=_both(guard, inner)))
        result = []
        for action in actions:
            if not isinstance(action, str):
                result.append(action)
                continue
            target, assigned = action, values[action]
            kept = ir.Pre(target)
            value = ir.If(tuple((c, assigned.get(c, kept)) for c, _ in branches[:-1]),
                          assigned.get(None, kept))
            result.append((target, value if guard is None else ir.If(((guard, value),), kept)))
        return result
