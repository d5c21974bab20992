"""Result files of long runs: written as they come, atomically, so a killed run can resume.

An output folder holds
  ``run.json``         resolved config, fingerprint, command line, git commit
  ``iterations.csv``   one row per finished iteration (appended)
  ``profiles/iter_NNNNN.npz``  profiles along x after each iteration
  ``checkpoint.npz``   the state after the last finished iteration (written last)
  ``summary.json``     progress and headline figures (rewritten each iteration)
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import io
import json
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np


def config_fingerprint(config: Any, **extra: Any) -> str:
    """SHA-256 of the resolved config (and extra run settings), independent of file paths."""
    data = dataclasses.asdict(config)
    data.pop("source_file", None)
    blob = json.dumps({"config": data, **extra}, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()


def git_commit() -> str | None:
    """``git rev-parse HEAD`` of the repository holding this package's source, or ``None``.

    ``None`` when git is missing, the package is installed outside a repository, or git
    fails or takes over 10 s; a result file then records ``"git_commit": null``.
    """
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            cwd=Path(__file__).resolve().parent,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    commit = out.stdout.strip()
    return commit if out.returncode == 0 and commit else None


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file and rename (never half-written)."""
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def atomic_write_json(path: str | Path, obj: Any) -> None:
    """Write ``obj`` as strict JSON to ``path`` atomically (temporary file, then rename).

    Strict: NaN and ±inf become ``null`` (JSON has neither; Python's default writes the
    invalid tokens ``NaN``/``Infinity``), and the text is made with ``allow_nan=False`` so
    nothing non-finite can slip through. Numpy scalars and arrays, tuples and paths are
    converted by :func:`jsonable`.

    Args:
        path: the file to write; its folder must exist.
        obj: a JSON-like value (dicts with string keys, lists, numbers, strings, None).

    Raises:
        TypeError: ``obj`` holds a value JSON cannot represent (e.g. a set or an object).
    """
    text = json.dumps(jsonable(obj), indent=2, allow_nan=False) + "\n"
    atomic_write_bytes(Path(path), text.encode("utf-8"))


def jsonable(obj: Any) -> Any:
    """``obj`` with non-finite floats as ``None`` and numpy values as Python ones.

    Dicts, lists and tuples are converted recursively (tuples become lists), numpy arrays
    become nested lists, numpy scalars Python scalars, :class:`~pathlib.Path` a string.
    """
    if isinstance(obj, bool | np.bool_):
        return bool(obj)
    if isinstance(obj, float | np.floating):
        value = float(obj)
        return value if math.isfinite(value) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, dict):
        return {k: jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, Path):
        return str(obj)
    return obj


def atomic_write_npz(path: Path, **arrays: np.ndarray) -> None:
    """Write an ``.npz`` atomically."""
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())


class RunFolder:
    """One long run's output folder."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.profiles = self.path / "profiles"
        self.csv = self.path / "iterations.csv"
        self.checkpoint = self.path / "checkpoint.npz"
        self.summary = self.path / "summary.json"
        self.run_file = self.path / "run.json"

    def create(self, config: Any, fingerprint: str, settings: dict[str, Any]) -> None:
        """Start a fresh run (removes earlier iteration files of this folder)."""
        self.profiles.mkdir(parents=True, exist_ok=True)
        for p in [self.csv, self.checkpoint, self.summary, *self.profiles.glob("iter_*.npz")]:
            p.unlink(missing_ok=True)
        atomic_write_json(
            self.run_file,
            {
                "fingerprint": fingerprint,
                "settings": settings,
                "command_line": sys.argv,
                "git_commit": git_commit(),
                "config": dataclasses.asdict(config),
            },
        )

    def fingerprint(self) -> str | None:
        """Fingerprint of the run recorded in this folder (None if there is none)."""
        if not self.run_file.is_file():
            return None
        return json.loads(self.run_file.read_text()).get("fingerprint")

    def append_row(self, row: dict[str, Any]) -> None:
        """Append one row to ``iterations.csv`` (header on the first row)."""
        new = not self.csv.is_file() or self.csv.stat().st_size == 0
        with open(self.csv, "a", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(row))
            if new:
                writer.writeheader()
            writer.writerow({k: repr(v) if isinstance(v, float) else v for k, v in row.items()})
            fh.flush()
            os.fsync(fh.fileno())

    def rows(self) -> list[dict[str, float]]:
        """All rows of ``iterations.csv`` as floats."""
        if not self.csv.is_file():
            return []
        with open(self.csv, newline="") as fh:
            return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(fh)]

    def truncate_rows(self, last_iteration: int) -> None:
        """Drop rows after ``last_iteration`` (left by a run killed before its checkpoint)."""
        if not self.csv.is_file():
            return
        with open(self.csv, newline="") as fh:
            lines = fh.read().splitlines(keepends=True)
        if not lines:
            return
        keep = [lines[0]]
        for line in lines[1:]:
            first = line.split(",", 1)[0]
            try:
                if int(float(first)) <= last_iteration:
                    keep.append(line)
            except ValueError:
                break  # a half-written last line
        atomic_write_bytes(self.csv, "".join(keep).encode())

    def write_profiles(self, iteration: int, **arrays: np.ndarray) -> None:
        """Profiles along x after ``iteration``."""
        atomic_write_npz(self.profiles / f"iter_{iteration:05d}.npz", **arrays)

    def load_profiles(self) -> list[dict[str, np.ndarray]]:
        """All per-iteration profiles, in order."""
        out = []
        for p in sorted(self.profiles.glob("iter_*.npz")):
            with np.load(p) as z:
                out.append({k: z[k] for k in z.files})
        return out
