"""Where episodes run: this process, local worker processes, or Ray.

:func:`run_tasks` runs :class:`~agents.episodes.Task` s and returns their results in task
order, whatever order they finish in, so results never depend on the backend or the number
of workers. ``progress`` (any callable) is called once per finished episode: the command line
passes a progress bar's ``update`` (:func:`progress_bar`).
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

from agents.episodes import EpisodeResult, Task, run_task

__all__ = ["BACKENDS", "import_ray", "progress_bar", "run_tasks"]

BACKENDS = ("local", "ray")
"""``local``: this process (1 worker) or a pool of spawned processes; ``ray``: Ray tasks."""

Progress = Callable[[int], Any] | None


def progress_bar(total: int, desc: str, enabled: bool | None = None) -> Any:
    """A tqdm progress bar on stderr counting episodes.

    Args:
        total: episodes to run.
        desc: the bar's label.
        enabled: show it; ``None``: only when stderr is a terminal (not in logs or pipes).

    Returns:
        The bar (a context manager; its ``update(n)`` counts finished episodes).
    """
    from tqdm import tqdm  # noqa: PLC0415

    if enabled is None:
        enabled = sys.stderr.isatty()
    return tqdm(total=total, desc=desc, unit="episode", file=sys.stderr, disable=not enabled)


def _run_here(tasks: Sequence[Task], progress: Progress) -> list[EpisodeResult]:
    threads = None
    if "torch" in sys.modules:  # a loaded model sets one thread: restore the caller's
        threads = sys.modules["torch"].get_num_threads()
    try:
        out = []
        for t in tasks:
            out.append(run_task(t))
            if progress is not None:
                progress(1)
        return out
    finally:
        if threads is not None:
            sys.modules["torch"].set_num_threads(threads)


def _run_local(tasks: Sequence[Task], workers: int, progress: Progress) -> list[EpisodeResult]:
    if workers <= 1 or len(tasks) <= 1:
        return _run_here(tasks, progress)
    import multiprocessing  # noqa: PLC0415

    # spawn: no fork of a parent that may hold torch/OpenMP threads
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(workers, len(tasks)), mp_context=ctx) as pool:
        futures = {pool.submit(run_task, t): i for i, t in enumerate(tasks)}
        done: list[EpisodeResult | None] = [None] * len(tasks)
        for fut in as_completed(futures):
            done[futures[fut]] = fut.result()
            if progress is not None:
                progress(1)
    return [r for r in done if r is not None]


def import_ray() -> Any:
    """The ``ray`` module.

    Raises:
        RuntimeError: Ray is not installed (the message says how to install it).
    """
    try:
        import ray  # noqa: PLC0415
    except ImportError as exc:
        raise RuntimeError(
            "backend='ray' needs Ray, an optional extra: pip install 'track-env[ray]' "
            "(or pip install ray); backend='local' needs nothing more"
        ) from exc
    return ray


def _run_ray(tasks: Sequence[Task], workers: int | None, progress: Progress) -> list[EpisodeResult]:
    ray = import_ray()
    started = not ray.is_initialized()
    if started:
        ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
    try:
        remote = ray.remote(num_cpus=1)(run_task)
        refs = [remote.remote(t) for t in tasks]
        pending = list(refs)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            if progress is not None:
                progress(len(ready))
        return list(ray.get(refs))
    finally:
        if started:
            ray.shutdown()


def run_tasks(
    tasks: Sequence[Task],
    workers: int,
    backend: str = "local",
    progress: Progress = None,
) -> list[EpisodeResult]:
    """Run the episodes; results in the order of ``tasks``.

    Args:
        tasks: the episodes.
        workers: processes (``local``; 1 runs in this process) or Ray CPUs (``ray``; used to
            start Ray unless it is already initialised).
        backend: ``"local"`` or ``"ray"``.
        progress: called with the number of newly finished episodes.

    Raises:
        ValueError: an unknown backend.
        RuntimeError: ``ray`` without Ray installed.
    """
    if backend == "ray":
        return _run_ray(tasks, workers, progress)
    if backend == "local":
        return _run_local(tasks, workers, progress)
    raise ValueError(f"backend = {backend!r}; allowed: {', '.join(map(repr, BACKENDS))}")
