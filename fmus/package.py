"""Packaging: compiles model.c with the shared runtime and zips the FMU
(modelDescription.xml, binaries/<platform>/<id>.so, and complete sources/)."""
from __future__ import annotations

import os
import platform
import shutil
import subprocess
import tempfile
import zipfile

RUNTIME = os.path.join(os.path.dirname(os.path.abspath(__file__)), "runtime")
FMI_HEADERS = os.path.join(RUNTIME, "fmi2")
CFLAGS = ["-std=c99", "-O2", "-fPIC", "-Wall", "-Wextra", "-Wno-unused-parameter",
          "-Wno-unused-function", "-Werror=implicit-function-declaration",
          "-fvisibility=hidden"]


class BuildError(Exception):
    """The C compiler failed; the message holds its output."""


def source_files() -> list:
    """The C files of an FMU's sources/ (the generated model first), as listed in
    modelDescription.xml."""
    return ["model.c"] + sorted(f for f in os.listdir(RUNTIME) if f.endswith(".c"))


def _headers() -> list:
    return ([os.path.join(RUNTIME, f) for f in sorted(os.listdir(RUNTIME)) if f.endswith(".h")]
            + [os.path.join(FMI_HEADERS, f) for f in sorted(os.listdir(FMI_HEADERS))])


def platform_folder() -> str:
    machine = platform.machine().lower()
    bits = "64" if machine in ("x86_64", "amd64", "aarch64", "arm64") else "32"
    system = {"Linux": "linux", "Darwin": "darwin", "Windows": "win"}[platform.system()]
    return f"{system}{bits}"


def compile_sources(source_dir: str, output: str) -> None:
    """Compiles the FMU sources in source_dir into the shared library `output`.
    Raises BuildError with the compiler's messages if it fails."""
    compiler = os.environ.get("CC", "cc")
    command = ([compiler, "-shared"] + CFLAGS + ["-I", source_dir, "-o", output]
               + [os.path.join(source_dir, f) for f in source_files()] + ["-lm"])
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise BuildError(f"the C compiler failed on the generated sources ({' '.join(command)}):\n"
                         f"{result.stderr.strip()}")


def write_fmu(identifier: str, model_c: str, model_description: str, output: str,
              *, compile_binary: bool = True) -> None:
    """Writes the FMU to `output` atomically (a failed build leaves no partial file)."""
    with tempfile.TemporaryDirectory(prefix="fmus-") as work:
        sources = os.path.join(work, "sources")
        os.makedirs(sources)
        with open(os.path.join(sources, "model.c"), "w") as f:
            f.write(model_c)
        for path in [os.path.join(RUNTIME, f) for f in source_files()[1:]] + _headers():
            shutil.copy(path, sources)
        files = {"modelDescription.xml": model_description}
        binary = None
        if compile_binary:
            binary = os.path.join(work, identifier + (".dll" if os.name == "nt" else
                                                      ".dylib" if platform.system() == "Darwin" else ".so"))
            compile_sources(sources, binary)
        output_dir = os.path.dirname(os.path.abspath(output))
        os.makedirs(output_dir, exist_ok=True)
        fd, partial = tempfile.mkstemp(dir=output_dir, suffix=".fmu.partial")
        os.close(fd)
        try:
            with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
                for name, text in files.items():
                    z.writestr(name, text)
                for f in sorted(os.listdir(sources)):
                    z.write(os.path.join(sources, f), f"sources/{f}")
                if binary:
                    z.write(binary, f"binaries/{platform_folder()}/{os.path.basename(binary)}")
            os.replace(partial, output)
        except BaseException:
            os.unlink(partial)
            raise
