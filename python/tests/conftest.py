"""Shared paths of the Python tests: the repository, the cshell tool, the examples."""
import os
import subprocess

import pytest

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
TOOL = os.environ.get("CSHELL_TOOL", os.path.join(ROOT, "build", "cshell"))
EXAMPLES = os.path.join(ROOT, "examples")


def example(*parts):
    return os.path.join(EXAMPLES, *parts)


def run_tool(*args):
    """Run the cshell tool; returns the completed process (stdout, stderr as text)."""
    return subprocess.run([TOOL, *map(str, args)], capture_output=True, text=True)


@pytest.fixture
def tool():
    if not os.access(TOOL, os.X_OK):
        pytest.fail("the cshell tool is not built: %s (run make)" % TOOL)
    return run_tool
