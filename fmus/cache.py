"""Built FMUs kept for reuse: build_cached() builds an FMU once for the same model, sources,
exporter, rumoca and compiler, and copies it out of the cache afterwards.  The test suite and
the MSL conformance run build the same models again and again, within a run and across runs
and processes; an FMU is a pure function of what the key covers, so a copy is the same FMU.

The key covers the class name, every file the build may read (the model's sources as
build.input_files lists them and the .mo files of every MODELICAPATH and --library folder), the exporter's
own files (fmus/, its runtime and headers), the rumoca version and the C compiler.  The
ModelWarnings of a build are kept with it and warned again on every copy.
"""
from __future__ import annotations

import fcntl
import hashlib
import json
import os
import shutil
import warnings
from contextlib import contextmanager

import rumoca

from . import build, filesystem, settings
from .backend import package
from .errors import ModelWarning

_EXPORTER = os.path.dirname(os.path.abspath(__file__))


def _key(path: str, model_name: str, compile_binary: bool, libraries=(),
         fmi_version: int = 2) -> str:
    digest = hashlib.sha256()

    def add(text):
        digest.update(text.encode() + b"\0")

    def add_file(name):
        add(name)
        add(filesystem.digest(name))

    add(model_name)
    add(f"compile_binary={compile_binary}")
    add(f"fmi_version={fmi_version}")
    add(rumoca.version())
    add(package.compiler_identity())
    add(os.path.abspath(path))
    for name in build.input_files(path):
        add_file(name)
    for folder in filter(None, os.environ.get("MODELICAPATH", "").split(os.pathsep)):
        add(os.path.abspath(folder))
        for name in filesystem.files_under(folder, (".mo", ".order")):
            add_file(name)
    for folder in libraries:   # --library folders (MODELICAPATH's are above, as before)
        add(os.path.abspath(folder))
        for name in filesystem.files_under(folder, (".mo", ".order")):
            add_file(name)
    for name in filesystem.files_under(_EXPORTER, (".py", ".c", ".h")):
        add_file(name)
    return digest.hexdigest()[:32]


@contextmanager
def _locked(lock_path: str):
    """Holds an exclusive lock on lock_path: a second process building the same FMU waits for
    the first and then copies its result."""
    with open(lock_path, "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def build_cached(path: str, model_name: str, output: str, *, compile_binary: bool = True,
                 libraries=(), fmi_version: int = 2) -> str:
    """Writes the FMU of model_name from path to output, as build.build_fmu(path, model_name,
    output, compile_binary=compile_binary, libraries=libraries, fmi_version=fmi_version)
    would, built at most once per key (see the module's docstring); warns the build's
    ModelWarnings.  Returns output.  Raises what build_fmu raises (a failed build is not
    kept); without a usable cache folder it simply builds."""
    root = settings.cache_root()
    if root is None:
        build.build_fmu(path, model_name, output, compile_binary=compile_binary,
                        libraries=libraries, fmi_version=fmi_version)
        return output
    folder = os.path.join(root, "fmus")
    os.makedirs(folder, exist_ok=True)
    key = _key(path, model_name, compile_binary, libraries, fmi_version)
    fmu, notes = os.path.join(folder, key + ".fmu"), os.path.join(folder, key + ".json")
    with _locked(os.path.join(folder, key + ".lock")):
        if not (os.path.exists(fmu) and os.path.exists(notes)):
            partial = os.path.join(folder, f".{key}.{os.getpid()}.fmu")
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", ModelWarning)
                build.build_fmu(path, model_name, partial, compile_binary=compile_binary,
                                libraries=libraries, fmi_version=fmi_version)
            messages = [str(w.message) for w in caught if issubclass(w.category, ModelWarning)]
            for other in (w for w in caught if not issubclass(w.category, ModelWarning)):
                warnings.warn_explicit(other.message, other.category, other.filename, other.lineno)
            with open(notes + ".partial", "w") as f:
                json.dump({"model": model_name, "warnings": messages}, f)
            os.replace(notes + ".partial", notes)
            os.replace(partial, fmu)
    with open(notes) as f:
        messages = json.load(f)["warnings"]
    shutil.copyfile(fmu, output)
    for message in messages:
        warnings.warn(ModelWarning(message), stacklevel=2)
    return output
