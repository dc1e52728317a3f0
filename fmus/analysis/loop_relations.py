"""The relations without an event (inside noEvent or smooth) in the algebraic loops Newton
solves, such as the limiter of the MSL's IdealizedOpAmpLimited, `noEvent(if V0*v_in > Vps then
Vps else ...)`, in an op amp's feedback loop.

Each is numbered as a piece relation of its block: where Newton fails from its guess,
solve_nonlinear holds the block's relations at each combination of values and solves the
smooth pieces (runtime/newton.c).  In the evaluation's blocks each also gets an event
indicator, after the model's own relations, which only Model Exchange uses: there, between
events, the relation keeps the value the last event gave it (runtime/events.c:
loop_gt ...), so that the loop is solved on one piece and its solution is a function of the
states, time and inputs, and the importer's integrator stops where the piece ends.  Without
it, where the loop has several solutions (a Schmitt trigger's two limits), the one an
evaluation found depended on the importer's trial points before it (fmpy's CVode on
MslNeedsTests.RelaxationOscillator: up to 14 V off, no message).  The FMU's own integrator
(Co-Simulation) keeps noEvent's meaning, no event: it goes to another piece between its
accepted points where the loop's branch ends."""
from dataclasses import replace

from .. import ir
from .solve import NonlinearBlock, leaves

_ORDERED = ("<", "<=", ">", ">=")


def number_loop_relations(model: ir.FlatModel, eval_steps: list, init_steps: list | None):
    """(model, count): the model with the event indicators of the evaluation's loop relations,
    `count` of them, counted after its own; sets each nonlinear block's `relations`
    (first, count) and rewrites its relations without an event with their piece number (and,
    in eval_steps, their event indicator)."""
    pieces, events = 0, model.n_relations
    seen = set()
    for steps, with_events in ((eval_steps, True), (init_steps or [], False)):
        for block in leaves(steps):
            if not isinstance(block, NonlinearBlock) or block.linear is not None \
                    or id(block) in seen:
                continue
            seen.add(id(block))
            first = pieces

            def number(e, with_events=with_events):   # (with_events bound per pass)
                nonlocal pieces, events
                if not (isinstance(e, ir.Relation) and e.event is None and e.time_event is None
                        and e.op in _ORDERED and (_continuous(e.lhs, model)
                                                  or _continuous(e.rhs, model))):
                    return None
                pieces += 1
                if with_events:
                    events += 1
                    return replace(e, piece=pieces - 1, event=events - 1)
                return replace(e, piece=pieces - 1)
            for a in block.inner:
                a.value = ir.rewrite(a.value, number)
            block.residuals = [replace(eq, residual=ir.rewrite(eq.residual, number))
                               for eq in block.residuals]
            block.relations = (first, pieces - first)
    return replace(model, n_relations=events), events - model.n_relations


def _continuous(e, model: ir.FlatModel) -> bool:
    """Whether e can change between events."""
    for n in ir.walk(e):
        if isinstance(n, (ir.Der, ir.Delay)) or (isinstance(n, ir.Ref) and n.name == "time"):
            return True
        if isinstance(n, ir.Ref) and n.name in model.variables:
            v = model.variables[n.name]
            if v.type == ir.REAL and v.variability == "continuous":
                return True
        if isinstance(n, ir.Element):
            v = model.variables.get(model.arrays[n.base][1][0])
            if v is not None and v.type == ir.REAL and v.variability == "continuous":
                return True
    return False


