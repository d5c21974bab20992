"""Shared fixtures: repository paths and cached physics systems.

Building a :class:`TrackSystem` assembles modal matrices and compiles nothing, but the same few
scenarios are built by many tests; one session-wide cache keeps them cheap. Tests must not mutate
a cached system (its public API is read-only: conditions are new objects).
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Callable
from functools import cache
from pathlib import Path

import pytest

if os.environ.get("PYTEST_XDIST_WORKER"):
    # one thread per worker: the workers already fill the cores, and BLAS, OpenMP (torch) and
    # numba threads on top of them only contend (set before numpy and torch are imported)
    for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
        os.environ.setdefault(_var, "1")

REPO_ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The repository root (holds README.md, configs/, scripts/)."""
    return REPO_ROOT


@pytest.fixture(scope="session")
def load_script():
    """``load_script("name.py")``: a module of ``scripts/`` (they are not a package)."""

    def load(filename: str):
        path = REPO_ROOT / "scripts" / filename
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module

    return load


@cache
def _system(scenario: str, numerics: str | None):
    from track_env.io.config_loader import load_config  # noqa: PLC0415
    from track_env.physics import TrackSystem  # noqa: PLC0415

    return TrackSystem(load_config(scenario, numerics=numerics))


@pytest.fixture(scope="session")
def track_system() -> Callable[..., object]:
    """``track_system(scenario, numerics="fast")`` → a cached :class:`TrackSystem`."""

    def build(scenario: str, numerics: str | None = "fast"):
        return _system(scenario, numerics)

    return build
