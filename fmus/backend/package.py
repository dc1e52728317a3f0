"""Packaging: compiles model.c with the shared runtime and zips the FMU
(modelDescription.xml, binaries/<platform>/<id>.so, and complete sources/), in FMI 2.0 or
FMI 3.0: the same model.c and runtime, with the FMI 3.0 API (fmi3_api.c, over the FMI 2.0 one)
and its tables (model_fmi3.c) added for FMI 3.0."""
from __future__ import annotations

import hashlib
import os
import platform
import secrets
import shutil
import subprocess
import tempfile
import zipfile
from contextlib import contextmanager, suppress

from .. import settings

# The exporter's folder (fmus/): the runtime beside its Python packages.
_EXPORTER = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RUNTIME = os.path.join(_EXPORTER, "runtime")
FMI_HEADERS = os.path.join(RUNTIME, "fmi2")
FMI3_HEADERS = os.path.join(RUNTIME, "fmi3")
FMI3_API = "fmi3_api.c"        # in the runtime, compiled into FMI 3.0 FMUs only
MODEL_FMI3 = "model_fmi3.c"    # generated beside model.c for FMI 3.0 (its ModelStructure)
BUILD_DESCRIPTION = "buildDescription.xml"   # FMI 3.0 lists the sources there
SETTINGS_HEADER = "settings.h"   # generated from settings.py into every FMU's sources
CFLAGS = ["-std=c99", "-O2", "-fPIC", "-Wall", "-Wextra", "-Wno-unused-parameter",
          "-Wno-unused-function", "-Werror=implicit-function-declaration",
          "-fvisibility=hidden"]
class BuildError(Exception):
    """The C compiler failed; the message holds its output."""


class OutputError(Exception):
    """An output file that must not or cannot be written; the message names it and why."""


def model_files(fmi_version: int = 2) -> list:
    """The generated C files of an FMU's sources/: model.c (the same in both standards), and
    for FMI 3.0 model_fmi3.c."""
    return ["model.c"] if fmi_version == 2 else ["model.c", MODEL_FMI3]


def runtime_files(fmi_version: int = 2) -> list:
    """The runtime's C files of an FMU's sources/ (fmi3_api.c only in FMI 3.0)."""
    return sorted(f for f in os.listdir(RUNTIME) if f.endswith(".c")
                  and (fmi_version == 3 or f != FMI3_API))


def source_files(fmi_version: int = 2, c_sources=()) -> list:
    """The C files of an FMU's sources/ (the generated ones first), as listed in
    modelDescription.xml (FMI 2.0) or sources/buildDescription.xml (FMI 3.0); c_sources: the
    C sources of the model's external functions (library_files)."""
    return model_files(fmi_version) + runtime_files(fmi_version) + library_files(c_sources)


# The preprocessor definitions a library's C sources are compiled with in an FMU: no file
# system (a table is given in the model, not read from a file; the MSL's sources then say so
# with ModelicaError), and the MSL's placeholder for the user's table function usertab.
C_DEFINITIONS = ("NO_FILE_SYSTEM", "DUMMY_FUNCTION_USERTAB")

# The external functions' side of the runtime: ModelicaUtilities.h for their C sources.
EXTERNAL = os.path.join(RUNTIME, "external")
MODELICA_UTILITIES = "modelica_utilities.c"
LIBRARY_PREFIX = "library_"   # a library C source's file in sources/: its definitions, then it


def library_files(c_sources) -> list:
    """The compiled C files of an FMU's sources/ for the C sources of its external functions
    (paths): modelica_utilities.c and, per source F.c, library_F.c: the definitions the FMU
    compiles it with (C_DEFINITIONS), then its text.  None for a
    model without external functions."""
    if not c_sources:
        return []
    return [MODELICA_UTILITIES] + [LIBRARY_PREFIX + os.path.basename(p) for p in c_sources]


def write_library_sources(directory: str, c_sources) -> None:
    """Writes into directory the C sources of the external functions, each as library_F.c
    (library_files), with the headers of their folders and modelica_utilities.c.
    Raises BuildError for two sources of one name."""
    names = [os.path.basename(p) for p in c_sources]
    if len(set(names)) != len(names):
        raise BuildError(f"two C sources of external functions have the same name: {names}")
    if not c_sources:
        return
    shutil.copy(os.path.join(EXTERNAL, MODELICA_UTILITIES), directory)
    for path in c_sources:
        folder = os.path.dirname(path)
        for header in sorted(f for f in os.listdir(folder) if f.endswith(".h")):
            if not os.path.exists(os.path.join(directory, header)):
                shutil.copy(os.path.join(folder, header), directory)
        with open(path, encoding="utf-8", errors="replace") as f:
            text = f.read()
        with open(os.path.join(directory, LIBRARY_PREFIX + os.path.basename(path)), "w") as f:
            f.write(f"/* {os.path.basename(path)}, a C source of the model's external functions, "
                    "as the FMU compiles it: the definitions below, then its text */\n"
                    + "".join(f"#define {d} 1\n" for d in C_DEFINITIONS)
                    + f'#line 1 "{os.path.basename(path)}"\n' + text)


def _headers(fmi_version: int = 2) -> list:
    folders = [FMI_HEADERS] + ([FMI3_HEADERS] if fmi_version == 3 else [])
    return ([os.path.join(RUNTIME, f) for f in sorted(os.listdir(RUNTIME)) if f.endswith(".h")]
            + [os.path.join(d, f) for d in folders for f in sorted(os.listdir(d))])


def _version_of(source_dir: str) -> int:
    """The FMI version of an FMU's sources/: 3 where they hold the FMI 3.0 API."""
    return 3 if os.path.exists(os.path.join(source_dir, FMI3_API)) else 2


def build_description_3(identifier: str, files: list) -> str:
    """sources/buildDescription.xml of an FMI 3.0 FMU: its C sources (FMI 3.0 lists them there
    instead of in modelDescription.xml)."""
    sources = "".join(f'\n      <SourceFile name="{f}"/>' for f in files)
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<fmiBuildDescription fmiVersion="3.0">\n'
            f'  <BuildConfiguration modelIdentifier="{identifier}">\n'
            f'    <SourceFileSet language="C99">{sources}\n    </SourceFileSet>\n'
            '  </BuildConfiguration>\n</fmiBuildDescription>\n')


def write_runtime_sources(directory: str, fmi_version: int = 2) -> None:
    """Copies the runtime's C files and headers into directory and writes settings.h there:
    everything an FMU's sources/ has but the generated files."""
    for path in [os.path.join(RUNTIME, f) for f in runtime_files(fmi_version)] + _headers(fmi_version):
        shutil.copy(path, directory)
    with open(os.path.join(directory, SETTINGS_HEADER), "w") as f:
        f.write(settings.c_header())


def platform_folder(fmi_version: int = 2) -> str:
    """The folder of binaries/ for this platform: FMI 2.0's linux64, FMI 3.0's x86_64-linux."""
    machine = platform.machine().lower()
    if fmi_version == 3:
        architecture = {"amd64": "x86_64", "arm64": "aarch64", "i686": "x86",
                        "i386": "x86"}.get(machine, machine)
        system = {"Linux": "linux", "Darwin": "darwin", "Windows": "windows"}[platform.system()]
        return f"{architecture}-{system}"
    bits = "64" if machine in ("x86_64", "amd64", "aarch64", "arm64") else "32"
    system = {"Linux": "linux", "Darwin": "darwin", "Windows": "win"}[platform.system()]
    return f"{system}{bits}"


def _compiler() -> str:
    return os.environ.get("CC", "cc")


def _run_compiler(commands: list, what: str) -> str:
    """Runs the compiler commands side by side; returns their messages (warnings).  Raises
    BuildError if one fails or cannot be run."""
    processes = []
    try:
        for command in commands:
            processes.append((command, subprocess.Popen(command, stdout=subprocess.PIPE,
                                                        stderr=subprocess.PIPE, text=True)))
    except OSError as exc:
        for _, process in processes:
            process.kill()
        raise BuildError(f"cannot run the C compiler '{commands[0][0]}' ({exc.strerror}); set CC "
                         "to a C compiler") from None
    messages, failed = [], None
    for command, process in processes:
        _, stderr = process.communicate()
        messages.append(stderr)
        if process.returncode != 0 and failed is None:
            failed = (command, stderr)
    if failed:
        raise BuildError(f"the C compiler failed on {what} ({' '.join(failed[0])}):\n"
                         f"{failed[1].strip()}")
    return "".join(messages)


_compiler_identities: dict = {}


def compiler_identity() -> str:
    """What tells one C compiler (CC, or cc) from another in a cache key: its path and version
    text.  Raises BuildError if it cannot be run."""
    compiler = _compiler()
    if compiler not in _compiler_identities:
        try:
            version = subprocess.run([compiler, "--version"], capture_output=True,
                                     text=True).stdout
        except OSError as exc:
            raise BuildError(f"cannot run the C compiler '{compiler}' ({exc.strerror}); set CC "
                             "to a C compiler") from None
        _compiler_identities[compiler] = f"{shutil.which(compiler) or compiler}\n{version}"
    return _compiler_identities[compiler]


def _object_sources(source_dir: str) -> list:
    """The C files of source_dir compiled once per compiler, flags and sources: the runtime's,
    then those of the external functions (library_files)."""
    return runtime_files(_version_of(source_dir)) + sorted(
        f for f in os.listdir(source_dir)
        if f == MODELICA_UTILITIES or (f.startswith(LIBRARY_PREFIX) and f.endswith(".c")))


def _compile_objects(source_dir: str, flags: list, directory: str) -> list:
    """Compiles the runtime's C files of source_dir (and the external functions' sources)
    into object files in directory, side by side; returns their paths in the order of
    _object_sources().  A library's own source is compiled without warnings: they are its
    authors' to read, not the model's."""
    objects, commands = [], []
    for name in _object_sources(source_dir):
        objects.append(os.path.join(directory, os.path.splitext(name)[0] + ".o"))
        quiet = ["-w"] if name.startswith(LIBRARY_PREFIX) else []
        commands.append([_compiler(), "-c", *flags, *quiet, "-I", source_dir, "-o", objects[-1],
                         os.path.join(source_dir, name)])
    _run_compiler(commands, "the runtime")
    return objects


def _cache_folder(folder: str, fill) -> str:
    """folder, made by fill(a fresh folder beside it) and renamed into place at once unless it
    exists (so that a reader never sees it half made, and two builds filling it at the same
    time both end with one whole folder).  Raises what fill raises."""
    if not os.path.isdir(folder):
        os.makedirs(os.path.dirname(folder), exist_ok=True)
        fresh = tempfile.mkdtemp(prefix=".partial-", dir=os.path.dirname(folder))
        try:
            fill(fresh)
            os.rename(fresh, folder)   # atomic; another build may have been first
        except OSError:
            if not os.path.isdir(folder):
                raise
        finally:
            shutil.rmtree(fresh, ignore_errors=True)
    return folder


def runtime_objects(source_dir: str, flags: list, work: str) -> list:
    """The object files of the runtime sources in source_dir compiled with flags: from the
    cache (compiled there first if this compiler, these flags and these sources were not
    compiled before), or, with the cache off, compiled into work.  Returns their paths in the
    order of runtime_files().  Raises BuildError if the compiler fails."""
    root = settings.cache_root()
    if root is None:
        return _compile_objects(source_dir, flags, work)
    key = hashlib.sha256(compiler_identity().encode())
    key.update("\0".join(flags).encode())
    for name in sorted(os.listdir(source_dir)):
        if name not in (*model_files(3), BUILD_DESCRIPTION) and name.endswith((".c", ".h")):
            with open(os.path.join(source_dir, name), "rb") as f:
                key.update(name.encode() + b"\0" + f.read() + b"\0")
    folder = _cache_folder(os.path.join(root, "runtime", key.hexdigest()[:20]),
                           lambda fresh: _compile_objects(source_dir, flags, fresh))
    return [os.path.join(folder, os.path.splitext(name)[0] + ".o")
            for name in _object_sources(source_dir)]


def compile_sources(source_dir: str, output: str, flags: list = CFLAGS) -> str:
    """Compiles the FMU sources in source_dir into the shared library `output`: model.c (and
    model_fmi3.c in FMI 3.0, each through model_object), linked with the runtime's objects
    (runtime_objects).  An FMI 3.0 library exports the fmi3 functions only (on Linux: the
    FMI 2.0 ones it is layered over are made local).  Returns the compiler's warnings about
    the generated files.  Raises BuildError with the compiler's messages if it fails or cannot
    be run."""
    version = _version_of(source_dir)
    with tempfile.TemporaryDirectory(prefix="fmus-objects-") as work:
        objects = runtime_objects(source_dir, flags, work)
        compiled = [model_object(source_dir, name, flags, work) for name in model_files(version)]
        # every symbol defined: an external function whose C source is missing fails here
        link = ["-Wl,-z,defs"] if platform.system() == "Linux" else []
        if version == 3 and platform.system() == "Linux":
            script = os.path.join(work, "fmi3.map")
            with open(script, "w") as f:
                f.write("{ global: fmi3*; local: *; };\n")
            link.append(f"-Wl,--version-script={script}")
        linked = _run_compiler([[_compiler(), "-shared", *flags, "-o", output,
                                 *[o for o, _ in compiled], *objects, *link, "-lm"]],
                               "the generated sources")
        return "".join(warnings for _, warnings in compiled) + linked


_SOURCES = "{sources}"   # the source folder in a cached compiler message


def model_object(source_dir: str, name: str, flags: list, work: str) -> tuple:
    """(object file, the compiler's warnings) of the generated file `name` in source_dir
    compiled with flags: from the cache when this compiler and flags have compiled the same
    preprocessed text before (so that an FMU's FMI 2.0 and FMI 3.0 builds, whose model.c is
    the same, compile it once), else compiled, into the cache or, with the cache off, into
    work.  Raises BuildError if the compiler fails."""
    source = os.path.join(source_dir, name)
    base = os.path.splitext(name)[0]
    command = [_compiler(), "-c", *flags, "-I", source_dir]
    root = settings.cache_root()
    if root is None:
        target = os.path.join(work, base + ".o")
        return target, _run_compiler([[*command, "-o", target, source]], "the generated sources")
    preprocessed = subprocess.run([_compiler(), "-E", "-P", *flags, "-I", source_dir, source],
                                  capture_output=True)
    if preprocessed.returncode != 0:
        raise BuildError(f"the C compiler failed on the generated sources ({source}):\n"
                         f"{preprocessed.stderr.decode(errors='replace').strip()}")
    key = hashlib.sha256(compiler_identity().encode())
    key.update("\0".join(flags).encode() + b"\0" + name.encode() + b"\0" + preprocessed.stdout)

    def compile_into(fresh):
        messages = _run_compiler([[*command, "-o", os.path.join(fresh, base + ".o"), source]],
                                 "the generated sources")
        with open(os.path.join(fresh, "warnings.txt"), "w") as f:
            f.write(messages.replace(source_dir, _SOURCES))
    folder = _cache_folder(os.path.join(root, "model", key.hexdigest()[:24]), compile_into)
    with open(os.path.join(folder, "warnings.txt")) as f:
        return os.path.join(folder, base + ".o"), f.read().replace(_SOURCES, source_dir)


def check_outputs(outputs: list, inputs: list) -> None:
    """Raises OutputError for an output path that must not or cannot be written: an input file,
    a directory, something other than a regular file (a device, a pipe), a path in a directory
    that does not exist or is not writable, or the same file given twice."""
    seen = set()
    for path in outputs:
        real = os.path.realpath(path)
        directory = os.path.dirname(real)
        if os.path.isdir(real):
            raise OutputError(f"{path}: is a directory (give the file to write)")
        if os.path.lexists(real) and not os.path.isfile(real):
            raise OutputError(f"{path}: exists and is not a regular file; refusing to replace it")
        if not os.path.isdir(directory):
            raise OutputError(f"{path}: the directory {os.path.dirname(path) or '.'} does not exist")
        if not os.access(directory, os.W_OK):
            raise OutputError(f"{path}: the directory {os.path.dirname(path) or '.'} is not writable")
        if os.path.exists(real) and any(os.path.exists(i) and os.path.samefile(real, i)
                                        for i in inputs):
            raise OutputError(f"{path}: is an input of the build (a Modelica source); refusing to "
                              "overwrite it")
        if real in seen:
            raise OutputError(f"{path}: given as two of the outputs")
        seen.add(real)


@contextmanager
def _all_or_none(paths: list):
    """{path: partial file} for each path, the partial created beside it with the usual mode
    (0666 less the umask); the partials are renamed onto their paths when the block succeeds
    and removed when it fails.  An OSError (read-only or full file system) becomes OutputError
    naming the first path."""
    partials = {}
    try:
        for path in paths:
            real = os.path.realpath(path)
            partial = os.path.join(os.path.dirname(real),
                                   f".{os.path.basename(real)}.{secrets.token_hex(4)}.partial")
            open(partial, "xb").close()
            partials[path] = partial
        yield partials
        for path, partial in partials.items():
            os.replace(partial, os.path.realpath(path))
        partials = {}
    except OSError as exc:
        path = {p: k for k, p in partials.items()}.get(exc.filename, paths[0])
        raise OutputError(f"{path}: cannot write: {exc.strerror or exc}") from None
    finally:
        for partial in partials.values():
            with suppress(OSError):
                os.unlink(partial)


def write_fmu(identifier: str, model_c: str, model_description: str, output: str,
              *, compile_binary: bool = True, texts: dict = None, fmi_version: int = 2,
              model_fmi3_c: str = None, c_sources=()) -> None:
    """Writes the FMU to `output`, and the text files `texts` ({path: text}) with it, all or none
    (a failed or interrupted build leaves every file as it was).  The sources are compiled in
    any case, so that an FMU whose sources do not build is never written; compile_binary=False
    leaves the binary out of the FMU.  fmi_version 3: an FMI 3.0 FMU, with model_fmi3_c (its
    tables) and sources/buildDescription.xml.  Raises BuildError if the compiler fails,
    OutputError if a file cannot be written."""
    texts = texts or {}
    try:
        with tempfile.TemporaryDirectory(prefix="fmus-") as work:
            sources = os.path.join(work, "sources")
            os.makedirs(sources)
            with open(os.path.join(sources, "model.c"), "w") as f:
                f.write(model_c)
            if fmi_version == 3:
                with open(os.path.join(sources, MODEL_FMI3), "w") as f:
                    f.write(model_fmi3_c)
                with open(os.path.join(sources, BUILD_DESCRIPTION), "w") as f:
                    f.write(build_description_3(identifier, source_files(3, c_sources)))
            write_runtime_sources(sources, fmi_version)
            write_library_sources(sources, c_sources)
            binary = os.path.join(work, identifier + (".dll" if os.name == "nt" else
                                                      ".dylib" if platform.system() == "Darwin" else ".so"))
            compile_sources(sources, binary)
            with _all_or_none([output] + list(texts)) as partial:
                with zipfile.ZipFile(partial[output], "w", zipfile.ZIP_DEFLATED) as z:
                    z.writestr("modelDescription.xml", model_description)
                    for f in sorted(os.listdir(sources)):
                        z.write(os.path.join(sources, f), f"sources/{f}")
                    if compile_binary:
                        z.write(binary, f"binaries/{platform_folder(fmi_version)}/"
                                        f"{os.path.basename(binary)}")
                for path, text in texts.items():
                    with open(partial[path], "w") as f:
                        f.write(text)
    except OSError as exc:   # the temporary build directory
        raise OutputError(f"{output}: cannot build in the temporary directory: "
                          f"{exc.strerror or exc}") from None
