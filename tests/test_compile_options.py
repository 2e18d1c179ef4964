"""The suite compiles with the command line's XLA options; these checks rerun part of it
with XLA's own (what a user's ``jax.jit`` gets)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from jaxflutter.cli.programs import CPU_COMPILER_OPTIONS

from .conftest import TEST_XLA_FLAGS

ROOT = Path(__file__).resolve().parents[1]


def test_test_flags_are_the_command_lines_compile_options():
    """Consistency check: conftest's XLA_FLAGS are CPU_COMPILER_OPTIONS, written as flags."""
    flags = dict(flag.removeprefix("--").split("=") for flag in TEST_XLA_FLAGS.split())
    assert flags == {name: str(value).lower() for name, value in CPU_COMPILER_OPTIONS.items()}
    if os.environ.get("JAXFLUTTER_TEST_XLA", "").strip().lower() != "default":
        assert TEST_XLA_FLAGS in os.environ["XLA_FLAGS"]


@pytest.mark.slow
def test_validation_holds_with_xlas_default_options(tmp_path):
    """The default tier's validation of the section solvers (paper values, closed forms,
    SciPy and NumPy references) passes when compiled with XLA's default options too."""
    env = dict(
        os.environ,
        JAXFLUTTER_TEST_XLA="default",
        JAXFLUTTER_TEST_CACHE=str(tmp_path / "cache"),
        XLA_FLAGS="",
    )
    modules = ("test_validation.py", "test_flutter.py", "test_onset.py", "test_vg.py")
    done = subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-m", "not slow"]
        + [str(ROOT / "tests" / name) for name in modules],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=1800,
    )
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-4000:]
