"""Shared fixtures of the Python package's tests: a work folder, the command-line tool, a small
expert dataset made by it, and the shipped models."""

import os
import pathlib
import subprocess

import pytest

MAZE = "maze:my-way-home-very-sparse"


@pytest.fixture(scope="session")
def work() -> pathlib.Path:
    path = pathlib.Path(os.environ.get("XACKTR_TEST_WORK", "/tmp/xacktr_python_tests"))
    path.mkdir(parents=True, exist_ok=True)
    return path


@pytest.fixture(scope="session")
def tool() -> str:
    path = os.environ.get("XACKTR_TOOL")
    if not path:
        pytest.skip("XACKTR_TOOL (the xacktr command-line tool) is not set")
    return path


@pytest.fixture(scope="session")
def dataset(work, tool) -> pathlib.Path:
    path = work / "maze.xexp"
    subprocess.run([tool, "expert", "solve", MAZE, "--episodes", "2", "--out", str(path)], check=True,
                   capture_output=True)
    return path


@pytest.fixture(scope="session")
def models() -> pathlib.Path:
    return pathlib.Path(os.environ.get("XACKTR_MODELS_DIR", pathlib.Path(__file__).parents[2] / "models"))
