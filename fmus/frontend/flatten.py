"""Front end: rumoca flattens the Modelica model; this module turns its flat model into ours.

`load(path, model_name)` returns an `ir.FlatModel` whose variables and equations are scalar:
arrays are expanded into elements named like FMI 2 array variables (`x[2]`, `k[1,3]`), array
expressions into one expression per element (`arrays.py`), bindings of non-parameters into
equations, enumerations into Integers holding their ordinals, algorithm sections into functions
of what they read, String parameters into their values.  rumoca's expansion of for-equations
is checked against the loop bodies.  Raises `ModelError` for a model rumoca rejects (saying
when that is a limit of rumoca) or one that uses a construct the back end does not support,
naming the construct and the file and line.
"""
from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import tempfile
import warnings

import rumoca

from .. import filesystem, ir, settings
from ..errors import ModelError, ModelWarning
from . import classes, modifiers, nested_classes, nested_returns, object_parameters
from . import libraries as libraries_module
from .nodes import (
    Sources,
)
from .source_index import SourceIndex, read_source
from .translator import Translator


def load(path: str, model_name: str, libraries=()) -> ir.FlatModel:
    """Flattens `model_name` from a .mo file or a package directory into an ir.FlatModel, with
    the library folders `libraries` and those of MODELICAPATH (fmus.frontend.libraries.roots).

    Raises ModelError if rumoca rejects the model or it uses an unsupported construct, or if
    the class is missing or not a model (saying what it is).  An unbalanced model is flattened
    anyway (padded to balance, the padding removed again), so that the structural analysis can
    name the equations and variables at fault.  A source file beside the model that is not
    UTF-8 is left out with a ModelWarning naming it (rumoca would refuse the whole package)."""
    if not os.path.exists(path):
        raise ModelError(f"{path}: no such file or directory")
    if os.path.isdir(path) and not os.path.exists(os.path.join(path, "package.mo")):
        raise ModelError(f"{path}: a package directory needs a package.mo")
    library_roots = libraries_module.roots(libraries)
    files = classes.source_files(path)
    unreadable = [f for f in files if not _is_utf8(f)]
    if not unreadable:
        return _load(path, model_name, files, lambda text: text, library_roots)
    for f in unreadable:
        warnings.warn(ModelWarning(f"{f}: not UTF-8 text (Modelica sources are UTF-8); left out"),
                      stacklevel=2)
    root = os.path.abspath(path if os.path.isdir(path) else os.path.dirname(path))
    with tempfile.TemporaryDirectory(prefix="fmus-sources-") as work:
        copy = os.path.join(work, os.path.basename(root))   # a package keeps its name
        for f in files:
            if f not in unreadable:
                target = os.path.join(copy, os.path.relpath(f, root))
                os.makedirs(os.path.dirname(target), exist_ok=True)
                shutil.copyfile(f, target)
        copied = os.path.normpath(os.path.join(copy, os.path.relpath(os.path.abspath(path), root)))

        def original(text):
            return text.replace(copy, root)
        try:
            return _load(copied, model_name, [f for f in files if f not in unreadable], original,
                         library_roots)
        except ModelError as exc:
            there = classes.read_classes(unreadable).get(model_name)
            if there:
                raise ModelError(f"{there.where()}: {model_name} is defined in a file that is not "
                                 "UTF-8 text; save it as UTF-8") from None
            raise ModelError(f"{original(str(exc))}\n(left out, not UTF-8: "
                             f"{', '.join(unreadable)})") from None


def _is_utf8(file: str) -> bool:
    try:
        with open(file, "rb") as f:
            f.read().decode("utf-8")
        return True
    except UnicodeDecodeError:
        return False
    except OSError:   # unreadable for another reason: rumoca's message will name it
        return True


@contextlib.contextmanager
def _modelica_path(folders: list):
    """MODELICAPATH set to folders (rumoca's sessions read it) for the time of the block."""
    before = os.environ.get("MODELICAPATH")
    os.environ["MODELICAPATH"] = os.pathsep.join(folders)
    try:
        yield
    finally:
        if before is None:
            del os.environ["MODELICAPATH"]
        else:
            os.environ["MODELICAPATH"] = before


def _load(path: str, model_name: str, files: list, original, library_roots=()) -> ir.FlatModel:
    """load() on sources rumoca can read; original(text) maps their paths to the user's.  With
    library folders, rumoca is given only the library files the model can reach (a copy:
    fmus.frontend.libraries.Subset), and its flat model is kept for the next build of the same sources
    (fmus.frontend.libraries.ParseCache); should rumoca fail on the copy, it is given the whole
    library folders instead."""
    if os.path.isdir(path):
        path = os.path.join(path, "package.mo")
    rewritten = {}
    if not library_roots:
        flat, sources, padded = _rumoca(path, model_name, files, original)
    else:
        flat, sources, padded, rewritten = _rumoca_with_libraries(path, model_name, files,
                                                                  original, list(library_roots))
    if padded:
        flat["variables"].pop(_PAD, None)
        # The padding equations are the ones that mention no variable.
        flat["equations"] = [eq for eq in flat["equations"]
                             if '"VarRef"' in json.dumps(eq["residual"])]
    return Translator(flat, Sources(sources), model_name, SourceIndex.of(path, rewritten)).model()


def _rumoca(path: str, model_name: str, files: list, original, roots=None, subset=None,
            may_rewrite=False):
    """rumoca's flat model of model_name loaded from path: (flat dict, Sources, padded).
    roots: the library folders to give it (MODELICAPATH), None to leave MODELICAPATH as it is;
    subset: the fmus.frontend.libraries.Subset the paths are in, whose original() is applied too;
    may_rewrite: whether a copy with the parameters bound to external objects rewritten can
    be tried (fmus.frontend.object_parameters): then a model with more equations than
    unknowns raises _Miscounted."""
    def back(text):
        return original(subset.original(text)) if subset is not None else original(text)
    context = _modelica_path(roots) if roots is not None else contextlib.nullcontext()
    with context:
        try:
            compiled = rumoca.Session().load(path, model=model_name)
            padded = False
        except rumoca.RumocaError as exc:
            balance = re.search(r"unbalanced model: (\d+) equations, (\d+) unknowns", str(exc))
            if not balance:
                if subset is not None and _NESTED_CLASS in str(exc):
                    raise _NestedClassReference() from None
                if subset is not None and _LOOKUP_FAILED.search(str(exc)):
                    raise _SubsetFailed() from None
                problem = ("resolve/parse failed" in str(exc) and
                           classes.why_not_exportable(classes.read_classes(files), model_name))
                if problem:
                    raise ModelError(f"{back(_given(path))}: {problem}") from None
                _refuse_external_object(path, model_name, exc, back)
                raise ModelError(f"{back(path)}: rumoca could not compile {model_name}:\n{back(str(exc))}"
                                 f"{_rumoca_limit(str(exc))}"
                                 f"{back(_where_rumoca_failed(path, model_name, str(exc)))}") from None
            missing = int(balance.group(2)) - int(balance.group(1))
            if missing < 0 and may_rewrite:
                raise _Miscounted() from None
            try:
                compiled = _padded(path, model_name, missing, exc)
            except ModelError as refused:
                _refuse_external_object(path, model_name, exc, back)
                raise ModelError(back(str(refused))) from None
            padded = True
        except BaseException as exc:   # pyo3's PanicException: rumoca's own internal error
            if isinstance(exc, (KeyboardInterrupt, SystemExit, GeneratorExit)):
                raise
            if subset is not None:
                raise _SubsetFailed() from None
            raise ModelError(f"{back(path)}: rumoca {rumoca.version()} failed inside on {model_name} "
                             f"(an internal error of the Modelica front end: {exc}); rewrite the "
                             "construct the message names, e.g. a reduction sum(... for ...) as "
                             "explicit terms") from None
    flat = compiled.to_dict("flat")
    # rumoca parses the whole package; the model depends on the files its spans point into.
    used = {int(i) for i in re.findall(r'"source": (\d+)', json.dumps(flat))}
    sources = [(fid, back(p), text) for fid, p, text in compiled.to_dict("dae")["source_map"]["files"]
               if fid in used]
    return flat, sources, padded


def _given(path: str) -> str:
    """The path the user named for a package.mo rumoca loaded: its package directory."""
    return os.path.dirname(path) if os.path.basename(path) == "package.mo" else path


# rumoca's messages for a name it could not look up: on a copy of part of the libraries, maybe
# a class the copy lacks, so the whole libraries are tried.  Any other failure comes after
# every name was found, each the class the whole libraries would give (fmus.frontend.libraries), and is
# rumoca's answer on the whole libraries too.
_LOOKUP_FAILED = re.compile(r"resolv|not found|unknown|undefined|no class|no such|parse", re.I)


class _SubsetFailed(Exception):
    """rumoca failed on the copy of the libraries: the build tries the whole libraries."""


class _NestedClassReference(Exception):
    """rumoca refused a nested class's reference to its own inherited member: the build tries
    the copy with such classes inlined (fmus.frontend.nested_classes)."""


# rumoca 0.10.2's message for it
_NESTED_CLASS = "from a lexically nested class is not allowed"


class _Miscounted(Exception):
    """rumoca counted more equations than unknowns where the copy has parameters bound to an
    external object: the build tries them rewritten (fmus.frontend.object_parameters)."""


def _rumoca_with_libraries(path: str, model_name: str, files: list, original,
                           library_roots: list):
    """_rumoca with the library folders library_roots, through the closure and the parse cache
    (fmus.frontend.libraries); returns (flat, sources, padded, {path: text} of the library
    files rumoca was given rewritten, fmus.frontend.object_parameters)."""
    cache_dir = settings.cache_root()
    cache_dir = os.path.join(cache_dir, "libraries") if cache_dir else None
    if cache_dir:
        os.makedirs(cache_dir, exist_ok=True)
    library_files = [f for root in library_roots for f in libraries_module.modelica_files(root)]
    source_files = filesystem.real_paths(files)
    infos = libraries_module.read_files(sorted(set(source_files) | set(library_files)), cache_dir)
    universe = libraries_module.Universe(infos)
    inside = libraries_module.package_root(path, library_roots)
    if inside is not None:   # the model's package is one of a library folder's packages
        start = [model_name] if model_name in universe.defined else []
    else:                    # the user's own package or file: all of it
        start = sorted({c for f in source_files if f in infos for c in infos[f][1].classes})
    if not start:   # no such class: the whole libraries, for rumoca's and the exporter's message
        return _rumoca(path, model_name, files, original, library_roots) + ({},)
    needed = universe.closure(start)
    library_set = set(library_files)
    subset_files = sorted(f for f in needed if f in library_set)
    given = subset_files + ([] if inside is not None else source_files)
    texts = _object_parameters_rewritten(subset_files, universe)
    cache = libraries_module.ParseCache(cache_dir)
    key = cache.key(f"{rumoca.version()} {object_parameters.VERSION} {nested_returns.VERSION} "
                    f"{nested_classes.VERSION}", model_name, path,
                    {f: infos[f][0] for f in given if f in infos})
    kept = cache.get(key)
    if kept is not None:
        flat, named, padded, used = kept
        sources = []
        for fid, name in named:
            try:
                with open(name, encoding="utf-8", errors="replace") as f:
                    sources.append((fid, name, used.get(name) or f.read()))
            except OSError:
                break
        else:
            return flat, sources, padded, used

    def on_copy(rewritten: dict):
        subset = libraries_module.Subset(subset_files, library_roots, rewritten)
        try:
            load_path = subset.copied(path) if inside is not None else path
            return _rumoca(load_path, model_name, files, original, subset.roots, subset,
                           may_rewrite=bool(texts) and "objects" not in tried)
        finally:
            subset.remove()
    used, tried = {}, set()
    try:
        while True:   # the copy as it is, then with what rumoca's failure asks for rewritten
            try:
                flat, sources, padded = on_copy(used)
                break
            except _Miscounted:   # (raised only before the objects' rewrite: may_rewrite)
                tried.add("objects")
                used = {**used, **texts}
            except _NestedClassReference:
                inlined = ({} if "nested" in tried else
                           _rewritten(subset_files, used, "encapsulated",
                                       nested_classes.rewrite))
                tried.add("nested")
                if not inlined:
                    raise _SubsetFailed() from None
                used = {**used, **inlined}
            except ModelError as exc:
                returns = (_rewritten(subset_files, used, "return", nested_returns.rewrite)
                           if _NESTED_RETURN in str(exc) and "returns" not in tried else {})
                if not returns:
                    raise
                tried.add("returns")
                used = {**used, **returns}
    except _SubsetFailed:
        return _rumoca(path, model_name, files, original, library_roots) + ({},)
    cache.put(key, flat, [(fid, name) for fid, name, _ in sources], padded, used)
    return flat, sources, padded, used


# rumoca 0.10.2's message for a return inside a loop (fmus.frontend.nested_returns)
_NESTED_RETURN = "a non-guarded nested return"


def _rewritten(files: list, texts: dict, word: str, rewrite) -> dict:
    """{path: text} of the library files among `files` (as in texts where given) that contain
    `word` and that `rewrite(path, text)` -> (text, names rewritten) changes, as rumoca is given
    them (fmus.frontend.nested_returns, fmus.frontend.nested_classes)."""
    rewritten = {}
    for path in files:
        text = texts.get(path) or read_source(path)
        if text is not None and word in text:
            new, names = rewrite(path, text)
            if names:
                rewritten[path] = new
    return rewritten


def _object_parameters_rewritten(files: list, universe) -> dict:
    """{path: text} of the library files among `files` with a parameter bound to a function
    of an external object, as rumoca is given them (fmus.frontend.object_parameters)."""
    objects = {name.rpartition(".")[2] for name, bases in universe.bases.items()
               if "ExternalObject" in bases}
    texts = {}
    for path in files if objects else ():
        text = read_source(path)
        if text is not None and any(name in text for name in objects):
            rewritten, names = object_parameters.rewrite(path, text, objects)
            if names:
                texts[path] = rewritten
    return texts


def _refuse_external_object(path: str, model_name: str, error, original):
    """Raises ModelError naming a component of the model whose class is an external object,
    if there is one (rumoca's `error` appended): rumoca 0.10.2 fails on some of them or
    miscounts the equations (a parameter bound to a function
    of one, `mu0 = getTable1DValueNoDer2(tableID, 1, 0)` in MSL's Clutch, is counted as an
    equation and not as an unknown).  Returns if there is none."""
    found = modifiers.external_object(model_name, SourceIndex.of(path))
    if found is None:
        return
    instance, class_name, where = found
    raise ModelError(
        f"{original(where)}: {instance}: rumoca {rumoca.version()} cannot compile {model_name} "
        f"with this external object ({class_name} extends ExternalObject, MLS 12.9.7):\n"
        f"{original(str(error))}") from None


_PAD = "fmus_balance_padding"

# What rumoca 0.10.2's messages mean for a model author, and how to write the model instead.
_UNDECLARED_SIGNAL = ("(MLS 9.1.3 adds the signal to the connector; rumoca does not): declare the "
                      "signal in the expandable connector")
_RUMOCA_LIMITS = [
    ("der(...) must have exactly one resolved variable-reference operand",
     "der() of an expression: rumoca accepts der() of a variable only; introduce a variable "
     "for the expression (v = expr) and differentiate it"),
    ("expected a numeric expression, found Enumeration",
     "Integer() of an enumeration variable in an equation: rumoca accepts it on parameters, "
     "in when-clauses and inside functions; compare the enumeration values instead, or call "
     "a function that returns Integer(e)"),
    ("multi-output algorithm",
     "an algorithm section that assigns several variables: rumoca accepts one assigned "
     "variable per algorithm section; split it, or write a function with several outputs"),
    ("is read before definition; checked start/pre initialization is required",
     "an algorithm section that reads a variable before it assigns it: rumoca rejects it; "
     "assign the variable first"),
    ("whose value where it is read differs from its value after the algorithm",
     "a relation in an algorithm section on a variable the algorithm assigned before: rumoca "
     "rejects it; test the expression the variable was assigned from"),
    ("declarative algorithm requires scalar assignments and conditionals",
     "a loop in a model's algorithm section: rumoca accepts assignments and if-statements "
     "there; move the loop into a function"),
    ("an array algorithm requires",
     "an algorithm section that assigns an array: rumoca accepts scalar assignments there; "
     "move it into a function with an array output"),
    ("selected redeclare class has no such member",
     "besides a redeclaration's own error, this is how it refuses a connect() inside a "
     "component that puts a signal on an expandable connector that does not declare it "
     f"{_UNDECLARED_SIGNAL}"),
    ("requires unsupported member augmentation",
     f"a connect() that puts a signal on an expandable connector that does not declare it "
     f"{_UNDECLARED_SIGNAL}"),
    ("event-generating relation in a structured equation",
     "a relation that generates events inside a for-equation: rumoca rejects it; wrap it in "
     "noEvent() if it needs no event, or write the loop's equations one by one"),
    ("for-equation range must be a constant range",
     "a for-equation over something other than a range a:b or a:step:b"),
    ("missing source scope for imports",
     "a tuple with its first output left out, (, b) = f(x): rumoca fails on it; name every "
     "output up to the last one wanted"),
    ("but the receiving tuple has",
     "a tuple with fewer places than the function has outputs: rumoca wants one per output; "
     "leave the last ones out with commas, (a, b, ) = f(x)"),
    ("external entry point",
     "an external function without its call written out; the exporter does not take "
     "external functions either (the FMU could not link their library)"),
    ("duplicate condition clock owner key",
     "a when-condition that combines several sample() ({s1, s2}, s1 or s2, also through "
     "Boolean variables): rumoca rejects it; combine them in an equation, any = s1 or s2, "
     "and write when any then"),
    ("function-call assignment must retain at least one output",
     "a call without outputs in an algorithm section (reinit() or terminate() in a "
     "when-statement): rumoca rejects it; write it in a when-equation"),
    ("time argument must have type `Real`, found `Integer`",
     "an Integer delay time, delay(x, 1): rumoca wants a Real one; write delay(x, 1.0)"),
    ("statement without a checked DAE owner",
     "a while-loop and an if-statement nested in each other in a function: rumoca rejects "
     "it; write the search as a for-loop with an if inside, or a while-loop whose condition "
     "does the test"),
]


def _rumoca_limit(message: str) -> str:
    """An explanation of a rumoca rejection the exporter knows, or ''."""
    for pattern, meaning in _RUMOCA_LIMITS:
        if pattern in message:
            return f"\nThis is a limit of rumoca {rumoca.version()} (the Modelica front end): {meaning}."
    return ""


def _where_rumoca_failed(path: str, model_name: str, message: str) -> str:
    """Source locations for a rumoca error: its validator's diagnostics (file:line:column with
    the source line), or else the first place where the model's class (or, breadth first, a
    class it uses) mentions a name the message quotes."""
    try:
        diagnostics = rumoca.validate(path, model=model_name)
    except Exception:  # the validator is only a help for the message
        diagnostics = []
    found = [d.message for d in diagnostics if getattr(d, "level", "") == "error"]
    if found:
        return "\n" + "\n".join(found)
    index = SourceIndex.of(path)
    notes = []
    for name in sorted(set(re.findall(r"'([A-Za-z_][\w.]*)'", message))):
        place = index.first_use(name.split(".")[-1], model_name)
        if place:
            notes.append(f"{place}: '{name}' is used here")
    return "\n" + "\n".join(notes) if notes else ""


def _padded(path: str, model_name: str, missing: int, error) -> rumoca.Model:
    """Compiles `model_name` extended with `missing` trivial equations (or -missing unused
    variables) so that rumoca accepts it."""
    padding = ("equation\n" + "  0.0 = 0.0;\n" * missing if missing > 0
               else f"  Real {_PAD}[{-missing}];\n")
    probe = f"\nmodel FmusBalanceProbe\n  extends {model_name};\n{padding}end FmusBalanceProbe;\n"
    try:
        if path.endswith("package.mo"):
            session = rumoca.Session(roots=[os.path.dirname(os.path.dirname(os.path.abspath(path)))])
            return session.loads(probe, model="FmusBalanceProbe")
        with open(path) as f:
            return rumoca.Session().loads(f.read() + probe, model="FmusBalanceProbe", filename=path)
    except rumoca.RumocaError:
        raise ModelError(f"{path}: rumoca could not compile {model_name}:\n{error}") from None
