"""Episode seeds for training/tuning and for evaluation: two disjoint ranges by construction.

Every episode is ``env.reset(seed=s)``. Anything fitted to episodes (rule parameters tuned by
:func:`agents.tuning.tune_rule`, learned policies) may only see seeds from
:data:`TRAIN_SEEDS` (0 … 9 999); :func:`agents.evaluate.evaluate` only accepts seeds from
:data:`EVAL_SEED_START` (100 000) upward. The gap between the two ranges makes an off-by-N
mistake (e.g. ``--seed-start 10000``) an error rather than a silent overlap.
"""

from __future__ import annotations

from collections.abc import Iterable

TRAIN_SEEDS = range(0, 10_000)
"""Seeds that training and rule tuning may use."""

EVAL_SEED_START = 100_000
"""First evaluation seed; evaluation seeds are ``EVAL_SEED_START`` and up."""

if TRAIN_SEEDS.stop > EVAL_SEED_START:  # a check that ``python -O`` keeps
    raise RuntimeError("training and evaluation seeds must not overlap")

VALIDATION_SEED_BASE = TRAIN_SEEDS.stop - 1000
"""9000: validation worker ``k`` is reset with ``VALIDATION_SEED_BASE + k`` before every
evaluation during training (the last 1000 of :data:`TRAIN_SEEDS`)."""

TRAIN_SEED_STRIDE = 100
"""Training worker ``w`` of a run with seed ``s`` is seeded with ``s * TRAIN_SEED_STRIDE + w``."""


def training_seeds(n: int, start: int = 0) -> list[int]:
    """``n`` consecutive training seeds from ``start``.

    Raises:
        ValueError: if any of them is outside :data:`TRAIN_SEEDS`.
    """
    return check_training_seeds(range(start, start + n))


def evaluation_seeds(n: int, start: int = EVAL_SEED_START) -> list[int]:
    """``n`` consecutive evaluation seeds from ``start``.

    Raises:
        ValueError: if ``start`` is below :data:`EVAL_SEED_START`.
    """
    return check_evaluation_seeds(range(start, start + n))


def check_training_seeds(seeds: Iterable[int]) -> list[int]:
    """The seeds as a list of ints, after checking that all are training seeds.

    Raises:
        ValueError: if the list is empty or a seed is outside :data:`TRAIN_SEEDS`.
    """
    out = [int(s) for s in seeds]
    if not out:
        raise ValueError("no training seeds given")
    bad = [s for s in out if s not in TRAIN_SEEDS]
    if bad:
        raise ValueError(
            f"seed(s) {bad[:5]} are not training seeds ({TRAIN_SEEDS.start}…"
            f"{TRAIN_SEEDS.stop - 1}); evaluation seeds ({EVAL_SEED_START}+) must never be "
            "used for tuning or training"
        )
    return out


def check_evaluation_seeds(seeds: Iterable[int]) -> list[int]:
    """The seeds as a list of ints, after checking that all are evaluation seeds.

    Raises:
        ValueError: if the list is empty or a seed is below :data:`EVAL_SEED_START`.
    """
    out = [int(s) for s in seeds]
    if not out:
        raise ValueError("no evaluation seeds given")
    bad = [s for s in out if s < EVAL_SEED_START]
    if bad:
        raise ValueError(
            f"seed(s) {bad[:5]} are not evaluation seeds (≥ {EVAL_SEED_START}); seeds below "
            "it are reserved for tuning and training"
        )
    return out


def train_seeds(seed: int, n_envs: int) -> list[int]:
    """Reset seeds of the training workers of a run: ``seed * TRAIN_SEED_STRIDE + w``.

    Args:
        seed: the run's seed, 0 … 89.
        n_envs: training workers, 1 … 100.

    Returns:
        One seed per worker.

    Raises:
        ValueError: ``n_envs`` outside 1 … 100, or a seed outside 0 … 8 999 (``seed`` > 89):
            the training seeds must stay below the validation seeds.
    """
    if not 1 <= n_envs <= TRAIN_SEED_STRIDE:
        raise ValueError(f"n_envs = {n_envs}; allowed: 1 … {TRAIN_SEED_STRIDE}")
    seeds = [seed * TRAIN_SEED_STRIDE + w for w in range(n_envs)]
    if seeds[0] < 0 or seeds[-1] >= VALIDATION_SEED_BASE:
        raise ValueError(
            f"seed = {seed}; allowed: 0 … {VALIDATION_SEED_BASE // TRAIN_SEED_STRIDE - 1} "
            f"(training seeds seed*{TRAIN_SEED_STRIDE}+worker stay below the validation "
            f"seeds {VALIDATION_SEED_BASE}+)"
        )
    return check_training_seeds(seeds)


def validation_seeds(n_eval_envs: int) -> list[int]:
    """Reset seeds of the validation workers before every evaluation during training.

    ``VALIDATION_SEED_BASE + k`` (9000 + k), inside :data:`TRAIN_SEEDS`: never one of the
    final evaluation seeds.

    Raises:
        ValueError: ``n_eval_envs`` outside 1 … 1000.
    """
    if not 1 <= n_eval_envs <= TRAIN_SEEDS.stop - VALIDATION_SEED_BASE:
        raise ValueError(f"n_eval_envs = {n_eval_envs}; allowed: 1 … 1000")
    return check_training_seeds(VALIDATION_SEED_BASE + k for k in range(n_eval_envs))
