"""The translator's external functions and objects (MLS 12.9): an `external "C"` function is a
call of a C function whose source the library ships beside its Modelica text (the MSL's
`Modelica/Resources/C-Sources`), compiled into the FMU so that it stays self-contained; an
external object (a class that extends ExternalObject) is a parameter its constructor makes
and its destructor frees."""
from __future__ import annotations

import os
import re

from .. import ir
from .nodes import Context, first_span, tag


class ExternalFunctions:
    """Methods of the translator (`translator.Translator`); they use its state and each other."""

    def external_function(self, name: str, fn: dict, ctx: Context) -> ir.Function:
        """The ir.Function of an external function: its inputs and outputs, and the C call
        (ir.ExternalCall) that is its body.  Refuses another language than C, a C function no
        source file of the library's IncludeDirectory defines, and arguments the exporter
        cannot pass (records, String outputs)."""
        external = fn["external"]
        if external.get("language") != "C":
            self.unsupported(f"external function {name} in language {external.get('language')!r} "
                             "(only \"C\")", ctx)
        function = ir.Function(name=name, inputs=[], outputs=[], locals=[], body=[],
                               location=ctx.where)
        fctx = ctx.but(function=function, no_event=True)
        function.inputs = [self.function_arg(a, fctx, external=True) for a in fn["inputs"]]
        function.outputs = [self.function_arg(a, fctx, external=True) for a in fn["outputs"]]
        for a in function.outputs:
            if a.type == ir.STRING or a.ndims:
                self.unsupported(f"external function {name}: the {'String' if not a.ndims else 'array'} "
                                 f"output {a.name}", ctx)
        c_name = external.get("function_name") or name.rsplit(".", 1)[-1]
        if external.get("args") is None:   # MLS 12.9.1.2: the default call f(inputs) = output
            args = tuple(ir.Local(a.name) for a in function.inputs)
            returns = function.outputs[0].name if function.outputs else None
        else:
            args = tuple(self.external_argument(a, fctx) for a in external["args"])
            returns = external.get("output_name")
        if len(function.outputs) > 1 or (function.outputs and returns is None):
            passed = {a.name for a in args if isinstance(a, ir.Local)}
            missing = [a.name for a in function.outputs if a.name != returns and a.name not in passed]
            if missing:
                self.unsupported(f"external function {name}: its output {missing[0]} is "
                                 "neither the C function's value nor one of its arguments", ctx)
        annotations = {".".join(a["name"]): a["value"] for a in external.get("annotations", [])}
        include = self.annotation_text(annotations.get("Include"), name, ctx)
        sources = self.c_sources(name, c_name, annotations, fn, ctx)
        function.external = ir.ExternalCall(c_name, args, returns, include, sources)
        return function

    def external_argument(self, node, ctx: Context):
        """An argument of the C call: an input or output of the function (Local), size(a, k),
        or an expression of them."""
        kind, body = tag(node)
        if kind == "VarRef" and not body["subscripts"] and body["name"]["name"] in {
                a.name for a in ctx.function.inputs + ctx.function.outputs}:
            return ir.Local(body["name"]["name"])
        return self.expr(node, ctx.but(argument=False))   # (refuses any other name)

    def annotation_text(self, value, name: str, ctx: Context) -> str:
        """The String of an annotation of an external function ("" if absent)."""
        if value is None:
            return ""
        kind, body = tag(value)
        if kind == "Literal" and "String" in body["value"]:
            return body["value"]["String"]
        self.unsupported(f"external function {name}: an annotation that is not a String literal",
                         ctx)

    def c_sources(self, name: str, c_name: str, annotations: dict, fn: dict, ctx: Context) -> tuple:
        """The C files that define c_name: in the library's IncludeDirectory, the file named
        after the function's prefix (the MSL's convention: ModelicaStandardTables_CombiTimeTable_init3
        in ModelicaStandardTables.c) and the files that complete it (ModelicaStandardTablesUsertab.c).
        Refuses where there is none: the exporter cannot link the binary library the
        annotation names."""
        folder = self.include_directory(annotations.get("IncludeDirectory"), name, fn, ctx)
        prefix = c_name.split("_")[0]
        libraries = annotations.get("Library")
        named = "" if libraries is None else f" (annotation Library: {_texts(libraries)})"
        if folder is None or not os.path.isfile(os.path.join(folder, prefix + ".c")):
            self.unsupported(f"external function {name}: no C source defines {c_name} "
                             f"({prefix}.c in the library's IncludeDirectory "
                             f"{folder or 'modelica://<library>/Resources/Include'}); an FMU of the "
                             f"exporter is self-contained and cannot link a binary library{named}",
                             ctx)
        files = sorted(f for f in os.listdir(folder)
                       if f.startswith(prefix) and f.endswith(".c") and f != prefix + ".c")
        return tuple(os.path.join(folder, f) for f in [prefix + ".c"] + files)

    def include_directory(self, value, name: str, fn: dict, ctx: Context) -> str | None:
        """The folder of an IncludeDirectory annotation (MLS 12.9.4; default
        modelica://<top-level package>/Resources/Include): a modelica:// URI resolved against
        the top-level package folder of the file the function is written in."""
        uri = self.annotation_text(value, name, ctx) if value is not None else ""
        path = self.sources.file_of(first_span(fn))
        if path is None:
            return None
        if not uri:
            top, rest = None, "Resources/Include"
        else:
            match = re.fullmatch(r"modelica://([^/]+)/?(.*)", uri)
            if match is None:
                self.unsupported(f"external function {name}: IncludeDirectory {uri!r} (only "
                                 "modelica:// URIs)", ctx)
            top, rest = match.group(1).split(".")[0], match.group(2)
        folder = os.path.dirname(os.path.abspath(path))
        while True:   # up to the top-level package: a folder with package.mo, none above
            parent = os.path.dirname(folder)
            if os.path.basename(folder) == top or (
                    top is None and not os.path.isfile(os.path.join(parent, "package.mo"))):
                break
            if parent == folder:
                return None
            folder = parent
        return os.path.join(folder, *rest.split("/")) if rest else folder

    def object_class(self, name: str) -> str | None:
        """The class of variable `name` if it is an external object (its constructor is an
        external function of the flat model whose output is of that class), else None."""
        class_name = self._written_class(name)
        fn = self.flat.get("functions", {}).get(class_name)
        if fn is None or not fn.get("external") or len(fn["outputs"]) != 1:
            return None
        output = fn["outputs"][0]
        if output.get("type_class") != "Class" or \
                output["type_name"].rsplit(".", 1)[-1] != class_name.rsplit(".", 1)[-1]:
            return None
        return class_name

    def _written_class(self, name: str) -> str | None:
        """The full name of the class of variable `name` among the flat model's functions
        (an external object's constructor has its class's name), or None.  rumoca gives the
        type as written, which an import makes short (`import Modelica.Blocks.Types.{
        ExternalCombiTable1D}` in the MSL's Clutch): that is the function whose name ends
        with it, or if several do, the one the variable's binding calls."""
        written = self.flat.get("variable_type_names", {}).get(name)
        if not written:
            return None
        functions = self.flat.get("functions", {})
        candidates = [f for f in functions if f == written or f.endswith("." + written)]
        if len(candidates) > 1:
            call = (self.flat["variables"].get(name, {}).get("start") or {}).get("FunctionCall")
            called = call["name"]["name"] if isinstance(call, dict) else None
            candidates = [f for f in candidates if f == called]
        return candidates[0] if len(candidates) == 1 else None

    def destructor(self, class_name: str, ctx: Context) -> str:
        """The ir.Function (its name, entered in self.functions) of the destructor of an
        external object class: rumoca does not give it, so it is read from the class's
        text, `external "C" f(object)` with the constructor's annotations."""
        name = f"{class_name}.destructor"
        if name in self.functions:
            return name
        constructor = self.flat["functions"][class_name]
        span = first_span(constructor)
        text = self.sources.file_text(span)
        short = class_name.rsplit(".", 1)[-1]
        start = text.rfind(short, 0, span["start"]) if text else -1
        end = text.find(f"end {short}", span["end"]) if start >= 0 else -1
        found = re.search(r"function\s+destructor\b.*?external\s+\"C\"\s+(\w+)\s*\(\s*(\w+)\s*\)",
                          text[start:end], re.S) if end > 0 else None
        if found is None:
            self.unsupported(f"external object class {class_name}: its destructor (a function "
                             "destructor with one input, external \"C\" f(input)) is not found",
                             ctx)
        made = self.functions[class_name]
        function = ir.Function(name=name, inputs=[ir.FunctionArg(found.group(2), ir.OBJECT, 0)],
                               outputs=[], locals=[], body=[], location=made.location)
        function.external = ir.ExternalCall(found.group(1), (ir.Local(found.group(2)),), None,
                                            made.external.include, made.external.sources)
        self.functions[name] = function
        return name


def _texts(value) -> str:
    """The Strings of an annotation value (a String or an array of them), joined."""
    kind, body = tag(value)
    if kind == "Literal":
        return str(next(iter(body["value"].values())))
    if kind == "Array":
        return ", ".join(_texts(e) for e in body["elements"])
    return "?"
