"""Empirical cumulative plastic settlement of the subgrade (Li & Selig 1996) with depth.

The subgrade is sliced in depth (layers → sublayers). For each column (one per subgrade
spring) and depth slice i of thickness h_i:

    ε_p,i [%] = a_i·(σ_i/σ_s,i)^{m_i}·N^{b_i},     S = Σ_i ε_p,i/100·h_i

σ_i is the stress at the slice's mid-depth caused by the surface contact pressures p_j of all
springs (:class:`SubgradeColumns`). With ``boussinesq_rectangles`` every spring loads a
B × d_s rectangle of an elastic half-space and the stresses superpose (Holl's corner formula),
so a pressure spike under one spring spreads along the track with depth as it does in the
ground; for a uniform pressure this is the strip solution. ``boussinesq_strip``,
``two_to_one`` and ``none`` treat columns independently (transverse spreading only).

``stress_measure: deviator`` turns the vertical stress into the deviator stress σ₁ − σ₃
(the stress of Li & Selig's triaxial tests) with the strip ratio :func:`deviator_ratio`;
``static_strength_model: mohr_coulomb`` replaces each layer's constant σ_s by the
compressive strength at the slice's overburden (:func:`mohr_coulomb_strength`), and
``strength_scale`` multiplies every σ_s (the calibration constant of the sensitivity study).

Variable stress uses **strain hardening** (physics/README.md §4): the equivalent number of
cycles that gives the current strain under the new stress,
N_eq = (ε_prev/(a(σ/σ_s)^m))^{1/b}, then ε = a(σ/σ_s)^m (N_eq + ΔN)^b. Under constant stress
this is exactly the single-shot formula.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from track_env.physics.longterm_params import SettlementModelParams


def strip_attenuation(depth: np.ndarray, width: float, method: str) -> np.ndarray:
    """Ratio σ_z/p of vertical stress at ``depth`` [m] to a uniform surface pressure p.

    ``boussinesq_strip`` (and ``boussinesq_rectangles`` for a uniform pressure): centreline
    of a strip load of width B on an elastic half-space, σ_z/p = (α + sin α)/π with
    α = 2·arctan(B/(2z)). ``two_to_one``: σ_z/p = B/(B + z). ``none``: 1.
    """
    z = np.asarray(depth, dtype=float)
    if method in ("boussinesq_strip", "boussinesq_rectangles"):
        alpha = 2.0 * np.arctan(width / (2.0 * np.maximum(z, 1e-12)))
        return (alpha + np.sin(alpha)) / np.pi
    if method == "two_to_one":
        return width / (width + z)
    if method == "none":
        return np.ones_like(z)
    raise ValueError(f"unknown attenuation method {method!r}")


def deviator_ratio(depth: np.ndarray, width: float) -> np.ndarray:
    """Ratio (σ₁ − σ₃)/σ_z on the centreline of a strip load of width B at ``depth`` [m].

    Boussinesq/Flamant strip (e.g. Poulos & Davis 1974, §2.4) [S]: σ_z = p(α + sin α)/π and
    σ₁ − σ₃ = 2p·sin α/π with α = 2·arctan(B/(2z)), so the ratio is 2 sin α/(α + sin α):
    0 at the surface (all-round pressure under a wide load), → 1 at depth. The deviator
    itself, 2p·sin α/π, peaks at z = B/2 and decays below.
    """
    z = np.asarray(depth, dtype=float)
    alpha = 2.0 * np.arctan(width / (2.0 * np.maximum(z, 1e-12)))
    return 2.0 * np.sin(alpha) / (alpha + np.sin(alpha))


def mohr_coulomb_strength(
    cohesion: np.ndarray,
    friction_angle_deg: np.ndarray,
    overburden: np.ndarray,
) -> np.ndarray:
    """Triaxial compressive strength (σ₁ − σ₃ at failure) [Pa] at an at-rest confinement.

    σ_s = 2c·cos φ/(1 − sin φ) + 2·σ_v0·sin φ: the Mohr–Coulomb deviator at failure,
    (2c·cos φ + 2σ₃·sin φ)/(1 − sin φ), with σ₃ = K0·σ_v0 and Jaky's K0 = 1 − sin φ [S].
    """
    phi = np.radians(np.asarray(friction_angle_deg, dtype=float))
    sin = np.sin(phi)
    return (
        2.0 * np.asarray(cohesion) * np.cos(phi) / (1.0 - sin) + 2.0 * np.asarray(overburden) * sin
    )


def _corner(x: np.ndarray, y: np.ndarray, z: float) -> np.ndarray:
    """σ_z/q below the corner of a uniformly loaded x × y rectangle at depth z (Holl), signed."""
    ax, ay = np.abs(x), np.abs(y)
    r = np.sqrt(ax**2 + ay**2 + z**2)
    val = (
        np.arctan(ax * ay / (z * r)) + ax * ay * z / r * (1 / (ax**2 + z**2) + 1 / (ay**2 + z**2))
    ) / (2 * np.pi)
    return np.sign(x) * np.sign(y) * val


_INFLUENCE_CACHE: OrderedDict[tuple, np.ndarray] = OrderedDict()
_INFLUENCE_CACHE_SIZE = 64  # matrices kept: a few layouts × their depth slices


def rectangle_influence(x: np.ndarray, width: float, length: float, z: float) -> np.ndarray:
    """Influence matrix A[k, j]: σ_z at depth z under point k (track centreline) per unit p_j.

    Spring j loads the rectangle [x_j − d/2, x_j + d/2] × [−B/2, B/2] with pressure p_j.
    The matrix depends on the geometry alone, and every reset of an environment builds the
    same ones again, so the last few are kept (read-only, exactly the values computed).
    """
    x = np.ascontiguousarray(x, dtype=float)
    key = (x.shape, x.tobytes(), float(width), float(length), float(z))
    hit = _INFLUENCE_CACHE.get(key)
    if hit is not None:
        _INFLUENCE_CACHE.move_to_end(key)
        return hit
    out = _rectangle_influence(x, width, length, z)
    out.flags.writeable = False
    _INFLUENCE_CACHE[key] = out
    while len(_INFLUENCE_CACHE) > _INFLUENCE_CACHE_SIZE:
        _INFLUENCE_CACHE.popitem(last=False)
    return out


def _rectangle_influence(x: np.ndarray, width: float, length: float, z: float) -> np.ndarray:
    dx = x[None, :] - x[:, None]
    x1, x2 = dx - length / 2, dx + length / 2
    y = width / 2
    return 2.0 * (_corner(x2, y, z) - _corner(x1, y, z))


@dataclass(frozen=True, eq=False)
class SubgradeColumns:
    """Depth slices below every subgrade spring and how surface pressure reaches them."""

    thickness: np.ndarray  # h_i [m], per slice
    depth: np.ndarray  # mid-depth z_i [m]
    a: np.ndarray  # [%]
    b: np.ndarray
    m: np.ndarray
    static_strength: np.ndarray  # σ_s [Pa]
    influence: tuple[np.ndarray, ...] | None  # per slice (n, n) matrices, or None
    ratio: np.ndarray  # uniform-pressure ratio σ_i/p per slice
    component: np.ndarray | None = None  # deviator/vertical per slice; None = vertical stress
    # the influence matrices stacked (n_slices, n, n): one batched product per stress call
    _stacked: np.ndarray | None = field(init=False, default=None, repr=False)

    def __post_init__(self) -> None:
        if self.influence is not None:
            object.__setattr__(self, "_stacked", np.stack(self.influence))

    @classmethod
    def from_params(
        cls, params: SettlementModelParams, x: np.ndarray, spacing: float, width: float
    ) -> SubgradeColumns:
        """Slice the configured layers below springs at ``x`` [m] with spacing [m]."""
        rows = []
        top = 0.0
        weight_above = 0.0  # overburden σ_v0 at the layer top [Pa]
        for layer in params.layers:
            h = layer.thickness / layer.sublayers
            for k in range(layer.sublayers):
                overburden = weight_above + (k + 0.5) * h * layer.unit_weight
                rows.append(
                    (
                        h,
                        top + (k + 0.5) * h,
                        layer.a,
                        layer.b,
                        layer.m,
                        layer.static_strength,
                        layer.cohesion,
                        layer.friction_angle,
                        overburden,
                    )
                )
            top += layer.thickness
            weight_above += layer.thickness * layer.unit_weight
        # one contiguous row per quantity: a strided view (a column of ``rows``) takes
        # another BLAS dot kernel than its deep copy does, so a copied env would drift ~1e-16
        arr = np.ascontiguousarray(np.array(rows, dtype=float).T)
        strength = arr[5]
        if params.static_strength_model == "mohr_coulomb":
            strength = mohr_coulomb_strength(arr[6], arr[7], arr[8])
        if params.strength_scale != 1.0:  # skipped at 1 so the default is bit for bit as before
            strength = strength * params.strength_scale
        influence = None
        if params.attenuation == "boussinesq_rectangles":
            influence = tuple(rectangle_influence(x, width, spacing, z) for z in arr[1])
        component = None
        if params.stress_measure == "deviator":
            component = deviator_ratio(arr[1], width)
        return cls(
            thickness=arr[0],
            depth=arr[1],
            a=arr[2],
            b=arr[3],
            m=arr[4],
            static_strength=strength,
            influence=influence,
            ratio=strip_attenuation(arr[1], width, params.attenuation),
            component=component,
        )

    def stress(self, surface: np.ndarray) -> np.ndarray:
        """Stress [Pa] at every column and slice, shape (n_columns, n_slices)."""
        p = np.maximum(np.asarray(surface, dtype=float), 0.0)
        if self.influence is None:
            vertical = p[:, None] * self.ratio
        else:
            # numpy's batched matmul runs the same matrix-vector product on every slice as
            # ``a @ p`` does, so this equals np.stack([a @ p for a in influence], axis=1) bit
            # for bit (tests/physics/test_physics_speed.py), in one call; C order as that stack
            vertical = np.ascontiguousarray((self._stacked @ p).T)
        if self.component is None:
            return vertical
        # deviator: the vertical stress times the strip's (σ₁ − σ₃)/σ_z at the slice depth
        return vertical * self.component

    def rate(self, stress: np.ndarray) -> np.ndarray:
        """Strain rate a·(σ/σ_s)^m [%] for slice stresses of shape (n_columns, n_slices)."""
        return self.a * (np.maximum(stress, 0.0) / self.static_strength) ** self.m

    def strain_after(self, strain: np.ndarray, rate: np.ndarray, cycles: float) -> np.ndarray:
        """Strain [%] after ``cycles`` more load cycles at ``rate`` (strain hardening)."""
        safe = np.where(rate > 0.0, rate, 1.0)
        n_eq = np.where(rate > 0.0, (strain / safe) ** (1.0 / self.b), 0.0)
        new = rate * (n_eq + cycles) ** self.b
        return np.where(rate > 0.0, np.maximum(new, strain), strain)

    def settlement(self, strain: np.ndarray) -> np.ndarray:
        """Column settlement S = Σ ε_i/100·h_i [m] for strains of shape (n_columns, n_slices)."""
        return strain @ self.thickness / 100.0


LOG_CYCLES_TOLERANCE = 1e-9
"""Width of the final bracket on log ΔN: ΔN is returned within this relative error."""
_CLOSE = 1e-11
"""Half-width of the pair of points that closes the bracket around a converged Newton root."""
_NEAR = 1e-6
"""Newton step on log ΔN below which the next iterate is taken as converged (error ~ step²)."""


def cycles_for_increment(
    columns: SubgradeColumns,
    strain: np.ndarray,
    rate: np.ndarray,
    target: float,
    lo: float,
    hi: float,
) -> float:
    """Load cycles ΔN in [lo, hi] after which the largest increment equals ``target`` [m].

    The largest column increment G(ΔN) [m] grows monotonically with ΔN. A bound is returned
    when the target lies outside [lo, hi]; otherwise the upper end of a bracket
    [u_a, u_b] on u = log ΔN with G(e^{u_a}) < target ≤ G(e^{u_b}) and
    u_b − u_a ≤ :data:`LOG_CYCLES_TOLERANCE`, the same result as a bisection on log ΔN to
    that tolerance (both lie in (root, root + tolerance]). The bracket shrinks by
    safeguarded Newton steps on log G(e^u), nearly linear in u (G ∝ ΔN^b while ΔN ≫ N_eq,
    ∝ ΔN while ΔN ≪ N_eq), with the analytic derivative of the largest column: about 6
    evaluations of the law instead of the bisection's ~36.
    """
    base = columns.settlement(strain)
    # the equivalent cycles of the strain reached do not depend on ΔN: computed once (the same
    # operations as strain_after, so G is evaluated bit for bit as the strain update does)
    positive = rate > 0.0
    safe = np.where(positive, rate, 1.0)
    n_eq = np.where(positive, (strain / safe) ** (1.0 / columns.b), 0.0)
    weight = columns.thickness / 100.0
    # slope factor of every slice: dε/dΔN = a(σ/σ_s)^m·b·(N_eq + ΔN)^(b−1)
    b_exp = columns.b
    rate_b = rate * b_exp
    slope_exp = b_exp - 1.0
    # where the rate is zero the strain stays: the `where` of strain_after as a mask, hoisted
    frozen = ~positive
    frozen_strain = strain[frozen]

    def largest(cycles: float) -> tuple[float, float]:
        """G(ΔN) and dG/d(log ΔN) of the largest column (0 where G is flat)."""
        shifted = n_eq + cycles
        new = rate * shifted**b_exp
        after = np.maximum(new, strain)
        after[frozen] = frozen_strain
        inc = columns.settlement(after) - base
        k = int(np.argmax(inc))
        # N_eq + ΔN > 0 (ΔN ≥ lo > 0): the power is finite
        grows = positive[k] & (new[k] > strain[k])
        slope = rate_b[k] * shifted[k] ** slope_exp
        return float(inc[k]), float(cycles * (slope[grows] @ weight[grows]))

    g_lo, d_lo = largest(lo)
    if g_lo >= target:
        return lo
    g_hi, d_hi = largest(hi)
    if g_hi <= target:
        return hi
    a, b = np.log(lo), np.log(hi)
    log_target = np.log(target)
    # Newton starts from the cap's end: there ΔN ≫ N_eq mostly and log G is nearly linear
    u, g, d = b, g_hi, d_hi
    last_step = np.inf
    while b - a > LOG_CYCLES_TOLERANCE:
        step = None
        if g > 0.0 and d > 0.0 and np.isfinite(d):
            step = (log_target - np.log(g)) * g / d  # Newton on log G
        if step is not None and abs(step) < _NEAR:
            # Newton's error after a step s is O(s²) ≪ _CLOSE here: a point just below and
            # one just above the predicted root close the bracket
            root = u + step
            trials = [t for t in (root - _CLOSE, root + _CLOSE) if a < t < b]
        elif step is None or not a < u + step < b or abs(step) > 0.5 * last_step:
            # Newton is used while it converges (steps at least halve) and stays inside the
            # bracket; otherwise a bisection, so the loop ends within twice its count
            trials = []
        else:
            trials = [u + step]
            last_step = abs(step)
        if not trials:
            trials = [0.5 * (a + b)]
            last_step = np.inf
        for t in trials:
            g_t, d_t = largest(float(np.exp(t)))
            if g_t < target:
                a = t
            else:
                b = t
            u, g, d = t, g_t, d_t
    return float(np.exp(b))
