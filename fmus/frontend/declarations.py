"""The translator's declarations: rumoca's flat variables into scalar `ir.Variable`s (arrays into
elements, enumerations into ordinals, String parameters into their values), with the equations
of their bindings."""
from __future__ import annotations

import itertools
import math

from .. import ir
from ..errors import ModelError
from . import arrays
from .nodes import (
    Context,
    _number,
    fold,
    tag,
)


class Declarations:
    """Methods of the translator (`translator.Translator`); they use its state and each other."""

    def register(self, name: str, var: dict):
        """Enters the variable's elements (type, variability, shape) without its attributes."""
        vtype, variability, causality, dims, names = self.kinds(name, var)
        for element in names:
            self.variables[element] = ir.Variable(name=element, type=vtype,
                                                  variability=variability, causality=causality)
        if dims:
            self.arrays[name] = (dims, names)

    def enumeration_types(self) -> dict:
        """canonical type id -> full name of the enumeration types (StateSelect and the
        other predefined ones left out).  rumoca names the literals in full
        (`Pkg.Types.Mode.on`) and the variables' types as written (`Types.Mode`)."""
        flat = self.flat
        qualified = sorted({n.rsplit(".", 1)[0] for n in self.enum_literals
                            if "'" not in n and n.count(".") >= 2})
        written = {}
        for name, var in flat["variables"].items():
            canonical = flat["effective_types"][str(var["type_id"])]["canonical_type"]
            written.setdefault(canonical, flat.get("variable_type_names", {}).get(name, ""))
        found = {}
        for canonical in flat.get("enumeration_type_roots", []):
            if canonical not in written:   # no variable of the type
                continue
            text = written[canonical]
            candidates = [q for q in qualified if q == text or q.endswith("." + text)]
            if candidates:
                found[canonical] = candidates[0]
        return found

    def nominal_value(self, e, ctx):
        """The nominal value (a scaling hint: the model description's `nominal` and the
        states' nominals an importer's integrator scales its tolerances by): a literal, or an
        expression of parameters evaluated at their values when the model is translated (the
        MSL's `phi_rel(nominal = if phi_nominal >= eps then phi_nominal else 1)`), which stay
        tunable.  None where there is none, or it is not a positive finite number."""
        value = _number(e)
        if value is None and e is not None:
            before = set(self.structural), dict(self._known)
            try:
                value = float(self.known(e, ctx, None, "the nominal value"))
            except (ModelError, TypeError, ValueError):
                value = None
            self.structural, self._known = before
        return value if value is not None and math.isfinite(value) and value > 0 else None

    def kinds(self, name: str, var: dict):
        ctx = Context(where=self.sources.location(var.get("source_span")))
        type_id = var["type_id"]
        canonical = self.flat["effective_types"][str(type_id)]["canonical_type"]
        if canonical in self.enum_types:
            return (ir.INTEGER,) + self._kinds(name, var, ir.INTEGER)
        if canonical == self.flat["predefined_types"].get("clock"):
            self.unsupported(f"Clock variable {name}: synchronous (clocked) equations are not "
                             "supported by the exporter (rumoca flattens them, but the FMU has "
                             "no clocked partitions)", ctx)
        if canonical not in self._type_names and self.object_class(name) is not None:
            if tag(var["variability"])[0] != "Parameter" or var["dims"]:
                self.unsupported(f"external object {name} that is not a scalar parameter", ctx)
            return ir.OBJECT, "parameter", "local", (), [name]
        if canonical not in self._type_names:
            self.unsupported(f"variable {name} of a type other than Real, Integer, Boolean or an "
                             "enumeration", ctx)
        return (self._type_names[canonical],) + self._kinds(name, var, self._type_names[canonical])

    def _kinds(self, name: str, var: dict, vtype: str):
        variability = tag(var["variability"])[0]
        variability = {"Parameter": "parameter", "Constant": "constant",
                       "Discrete": "discrete"}.get(variability, "continuous")
        if vtype != ir.REAL and variability == "continuous":
            variability = "discrete"
        causality = tag(var["causality"])[0]
        top_level = "." not in name
        causality = {"Input": "input", "Output": "output"}.get(causality, "local")
        if not top_level:
            causality = "local"   # inputs/outputs of sub-components are ordinary variables
        dims = tuple(var["dims"])
        indices = list(itertools.product(*[range(1, n + 1) for n in dims])) if dims else [()]
        names = [f"{name}[{','.join(map(str, i))}]" if i else name for i in indices]
        return variability, causality, dims, names

    def enumeration_of(self, type_id) -> str | None:
        """The enumeration type name of a variable's type id (None if not an enumeration);
        records the type's literals for the model description."""
        canonical = self.flat["effective_types"][str(type_id)]["canonical_type"]
        name = self.enum_types.get(canonical)
        if name is not None and name not in self.enumerations:
            declared = self.source_index.enumeration(name) if self.source_index else None
            literals = sorted(((n.rsplit(".", 1)[1], k) for n, k in self.enum_literals.items()
                               if n.rsplit(".", 1)[0] == name and "'" not in n), key=lambda x: x[1])
            descriptions = dict(declared[1]) if declared else {}
            self.enumerations[name] = (declared[0] if declared else "",
                                       [(lit, descriptions.get(lit, "")) for lit, _ in literals])
        return name

    def declare(self, name: str, var: dict):
        ctx = Context(where=self.sources.location(var.get("source_span")))
        vtype, variability, causality, dims, names = self.kinds(name, var)
        fixed = var.get("fixed")
        # per element where rumoca gives one per element (fixed = {true, false})
        fixed_of = [bool(f) if f is not None else None for f in fixed] \
            if isinstance(fixed, list) and fixed and len(fixed) == len(names) else None
        if isinstance(fixed, list):
            fixed = any(bool(f) for f in fixed) if fixed else None
        starts = self.per_element(var.get("start"), names, ctx, f"start value of {name}")
        bindings = [None] * len(names)
        if variability in ("parameter", "constant"):
            bindings = self.per_element(var.get("binding"), names, ctx, f"binding of {name}")
        limits = {key: self.per_element(var.get(key), names, ctx, f"{key} of {name}")
                  for key in ("min", "max", "nominal")}
        enumeration = self.enumeration_of(var["type_id"])
        if enumeration is not None:   # the default start of an enumeration is its first value
            starts = [ir.Const(1, ir.INTEGER) if x is None else x for x in starts]
        for k, element in enumerate(names):
            start, binding = starts[k], None
            if variability == "parameter" and fixed is False:
                # computed by the initialization (MLS 8.6): its binding, if any, is an
                # equation of it and its start value a guess
                binding = fold(bindings[k]) if bindings[k] is not None else None
            elif variability in ("parameter", "constant"):
                binding = bindings[k]
                if binding is None:
                    binding = start
                binding = fold(binding)
                if isinstance(binding, ir.Const):
                    start, binding = binding, None
            self.variables[element] = ir.Variable(
                name=element, type=vtype, variability=variability, causality=causality,
                start=fold(start) if start is not None else None,
                fixed=fixed_of[k] if fixed_of is not None else fixed,
                binding=binding, unit=var.get("unit"), display_unit=var.get("display_unit"),
                description=var.get("description"),
                min=_number(limits["min"][k]), max=_number(limits["max"][k]),
                nominal=self.nominal_value(limits["nominal"][k], ctx),
                array=name if dims else None, location=ctx.where, enumeration=enumeration,
                state_select=str(var.get("state_select") or "Default").lower())

    def per_element(self, node, names: list, ctx: Context, what: str) -> list:
        """The value of an attribute or binding for each element of a variable: the elements of
        an array value, or a scalar value for every element (`each`).  None where absent."""
        if node is None:
            return [None] * len(names)
        value = self.value(node, ctx)
        if not isinstance(value, arrays.Array):
            return [value] * len(names)
        if value.size != len(names):
            self.fail(f"the {what} has {value.size} elements for {len(names)}", ctx, node)
        return list(value.items)

    def check_parameter_binding(self, var: ir.Variable):
        for node in ir.walk(var.binding):
            if isinstance(node, ir.Ref) and node.name in self.variables:
                other = self.variables[node.name]
                if other.variability not in ("parameter", "constant"):
                    raise ModelError(f"{var.location}: parameter {var.name} depends on "
                                     f"{other.variability} variable {other.name}")
            if isinstance(node, (ir.Der, ir.Pre)) or (isinstance(node, ir.Ref) and node.name == "time"):
                raise ModelError(f"{var.location}: parameter {var.name} depends on time")

    def binding_equations(self, name: str, var: dict) -> list:
        """A non-parameter variable with a binding (`Real y = f(x)`) is an equation."""
        names = self.arrays[name][1] if name in self.arrays else [name]
        if var.get("binding") is None or not names or self.variables[names[0]].variability in (
                "parameter", "constant"):
            return []
        ctx = Context(where=self.sources.location(var.get("source_span")))
        result = []
        for element, value in zip(names, self.per_element(var["binding"], names, ctx,
                                                          f"binding of {name}")):
            residual = ir.Op("-", (ir.Ref(element), value))
            result.append(ir.Equation(residual, ctx.where, f"{element} = {ir.format_expr(value)}"))
        return result
