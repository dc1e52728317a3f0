"""Shared fixtures: the exporter's test models built once per session."""
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from fmus.build import build_fmu  # noqa: E402

TEST_MODELS = os.path.join(ROOT, "tests", "models", "ExporterTests.mo")
FMU_DIR = os.path.join(ROOT, "build", "fmus")


@pytest.fixture(scope="session")
def test_fmu(tmp_path_factory):
    """build(name) -> path of the FMU of ExporterTests.<name>, built once per session."""
    built = {}
    directory = tmp_path_factory.mktemp("fmus")

    def build(name):
        if name not in built:
            path = str(directory / f"{name}.fmu")
            build_fmu(TEST_MODELS, "ExporterTests." + name, path)
            built[name] = path
        return built[name]
    return build
