"""Subgrade contact inside a bay: the ``linear_gap`` model of ``numerics.subgrade_contact``.

With ``subgrade_contact: point`` (the default, the model of physics/README.md §3) spring j
carries F_j = max(0, k_s c_j + c_s ċ_j) while c_j > 0, from the compression c_j = z_b(x_j) − s_j
at its own node: a contact edge can only sit on a spring, so the unsupported length and the
stress next to a gap edge jump as a settlement wave moves by less than a spring spacing.

``linear_gap`` treats the springs as the nodes of a continuous non-tension Winkler bed: the
compression c(x) and its rate ċ(x) vary linearly between neighbouring springs (spacing d_s,
local coordinate t ∈ [0, 1] from node a to node b), the pressure per unit length is

    p(x) = (k_s c(x) + c_s ċ(x)) / d_s   where c(x) > 0 and k_s c + c_s ċ > 0, else 0

(the damper never pulls, as in the point model), and each spring receives the pressure weighted
with its linear shape function (hat), integrated exactly over the contact part of the bay:

    F_a += ∫ Q(t) (1 − t) dt,   F_b += ∫ Q(t) t dt,   Q(t) = Q_a + (Q_b − Q_a) t,
    Q = k_s c + c_s ċ, over the sub-interval [t0, t1] where both c(t) > 0 and Q(t) > 0.

So partial contact inside a bay, its force and its tangent stiffness are exact for a
piecewise-linear gap, and a contact edge moves continuously with the wave. In full contact this
is the consistent (Galerkin) Winkler foundation, node forces k_s·(c_{j−1} + 4 c_j + c_{j+1})/6
for a static state, which carries the same total load as the point springs. The two end springs
take half a bay each beyond them as a point spring (k_s/2), so a uniform compression c gives
every spring k_s c, as the point model does. The static energy Σ k_s ∫ max(0, c)²/2 dt (+ the
end halves) is convex and C¹ in the slab coordinates, so the static solve stays unique
(:class:`~track_env.physics.static.StaticSolver`).

Also here: the contact edge by interpolation (unsupported length measured where the linear
gap exceeds the tolerance, resolved below the bay) and the largest gap from a parabola through
the deepest spring and its neighbours.
"""

from __future__ import annotations

import numba
import numpy as np

SUBGRADE_CONTACT_MODELS = ("point", "linear_gap")
"""Allowed values of ``numerics.subgrade_contact``."""


@numba.njit(cache=True, inline="always")
def _positive_part(lo: float, hi: float, fa: float, fb: float) -> tuple[float, float]:
    """Intersect [lo, hi] with the sub-interval of [0, 1] where fa + (fb − fa) t > 0."""
    if fa > 0.0:
        if fb <= 0.0:
            root = fa / (fa - fb)
            if root < hi:
                hi = root
    elif fb > 0.0:
        root = fa / (fa - fb)
        if root > lo:
            lo = root
    else:
        hi = lo  # nowhere positive
    return lo, hi


@numba.njit(cache=True)
def linear_gap_forces(k_s, c_s, settlement, bz, bv, fs):  # fmt: skip
    """Subgrade spring forces ``fs`` [N] of the ``linear_gap`` contact (allocation-free).

    Args:
        k_s: point-spring stiffness of one spring, k·(B/2)·d_s [N/m].
        c_s: its damping [N·s/m].
        settlement: subgrade surface settlement s_j at the springs [m].
        bz: slab displacement at the springs [m] (downward positive).
        bv: slab velocity at the springs [m/s].
        fs: output, one force per spring (compression positive).
    """
    linear_gap_forces_profile(k_s, np.ones(0), c_s, settlement, bz, bv, fs)


@numba.njit(cache=True)
def linear_gap_forces_profile(k_s, factor, c_s, settlement, bz, bv, fs):  # fmt: skip
    """:func:`linear_gap_forces` with a support stiffness factor per spring (stiffness.py).

    ``factor`` empty: uniform k_s (the scalar path). Else spring j has f_j·k_s; the bay
    between springs a and b carries Q = k_ab c + c_s ċ with its mean k_ab = (k_a + k_b)/2
    (so the static energy stays convex, its forces the exact gradient), the half bays beyond
    the end springs their own k.
    """
    n = bz.shape[0]
    for j in range(n):
        fs[j] = 0.0
    if n == 0:
        return
    uniform = factor.shape[0] == 0
    # end halves: a point spring of half stiffness beyond each end spring
    for j in (0, n - 1):
        c = bz[j] - settlement[j]
        if c > 0.0:
            k_j = k_s if uniform else k_s * factor[j]
            q = k_j * c + c_s * bv[j]
            if q > 0.0:
                fs[j] += 0.5 * q
    ca = bz[0] - settlement[0]
    qa = k_s * ca + c_s * bv[0]  # with a profile each bay recomputes it with its own k
    for j in range(n - 1):
        cb = bz[j + 1] - settlement[j + 1]
        if uniform:
            qb = k_s * cb + c_s * bv[j + 1]
        else:
            k_ab = 0.5 * (k_s * factor[j] + k_s * factor[j + 1])
            qa = k_ab * ca + c_s * bv[j]
            qb = k_ab * cb + c_s * bv[j + 1]
        if ca > 0.0 or cb > 0.0:
            lo, hi = _positive_part(0.0, 1.0, ca, cb)
            lo, hi = _positive_part(lo, hi, qa, qb)
            if hi > lo:
                dq = qb - qa
                s1 = hi - lo
                s2 = 0.5 * (hi * hi - lo * lo)
                s3 = (hi * hi * hi - lo * lo * lo) / 3.0
                i0 = qa * s1 + dq * s2
                i1 = qa * s2 + dq * s3
                fs[j] += i0 - i1
                fs[j + 1] += i1
        ca, qa = cb, qb


def _contact_interval(ca: np.ndarray, cb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per bay, the sub-interval [t0, t1] of [0, 1] where c(t) = ca + (cb − ca) t > 0."""
    with np.errstate(divide="ignore", invalid="ignore"):
        root = np.where(ca != cb, ca / (ca - cb), 0.0)
    t0 = np.where(ca > 0.0, 0.0, np.where(cb > 0.0, root, 0.0))
    t1 = np.where(ca > 0.0, np.where(cb > 0.0, 1.0, root), np.where(cb > 0.0, 1.0, 0.0))
    return t0, t1


def static_forces_and_tangent(
    k_s: float | np.ndarray, compression: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Static ``linear_gap`` spring forces, their tangent stiffness and the contact energy.

    Args:
        k_s: point-spring stiffness of one spring [N/m], or one per spring (a support
            stiffness profile: each bay then has the mean of its two springs, the half bays
            beyond the ends their end spring's, as :func:`linear_gap_forces_profile`).
        compression: c_j = z_b(x_j) − s_j at the springs [m] (> 0 in contact).

    Returns:
        (forces [N], tangent diagonal [N/m], tangent off-diagonal [N/m] between spring j and
        j + 1, energy [J]): forces = ∂energy/∂c, the tangent = ∂forces/∂c (tridiagonal,
        symmetric), both exact for the piecewise-linear compression.
    """
    c = np.asarray(compression, dtype=float)
    n = len(c)
    f = np.zeros(n)
    diag = np.zeros(n)
    off = np.zeros(max(n - 1, 0))
    if n == 0:
        return f, diag, off, 0.0
    energy = 0.0
    if np.ndim(k_s) == 0:
        k_end = (k_s, k_s)
    else:  # per spring: the bays take the mean of their two springs
        k_nodes = np.asarray(k_s, dtype=float)
        k_end = (float(k_nodes[0]), float(k_nodes[-1]))
        k_s = 0.5 * (k_nodes[:-1] + k_nodes[1:])
    for j, k_j in zip((0, n - 1), k_end, strict=True):  # n = 1: both halves on the one spring
        if c[j] > 0.0:
            f[j] += 0.5 * k_j * c[j]
            diag[j] += 0.5 * k_j
            energy += 0.25 * k_j * c[j] ** 2
    ca, cb = c[:-1], c[1:]
    t0, t1 = _contact_interval(ca, cb)
    dc = cb - ca
    s1 = t1 - t0
    s2 = (t1**2 - t0**2) / 2
    s3 = (t1**3 - t0**3) / 3
    i0 = k_s * (ca * s1 + dc * s2)
    i1 = k_s * (ca * s2 + dc * s3)
    f[:-1] += i0 - i1
    f[1:] += i1
    diag[:-1] += k_s * (s1 - 2 * s2 + s3)  # ∫(1 − t)²
    diag[1:] += k_s * s3  # ∫t²
    off[:] = k_s * (s2 - s3)  # ∫t(1 − t)
    energy += float(np.sum(0.5 * k_s * (ca**2 * s1 + 2 * ca * dc * s2 + dc**2 * s3)))
    return f, diag, off, energy


def interpolated_lost_length(opening: np.ndarray, spacing: float, tolerance: float) -> float:
    """Length [m] over which a linearly interpolated opening exceeds ``tolerance``.

    ``opening`` is the signed gap s_j − z_b(x_j) at the springs [m], negative where the slab
    presses into the subgrade (pass it unclipped: a gap clipped at 0 would move each edge).
    Between neighbouring springs it is linear, so each contact edge is found by interpolation
    inside its bay; the half bay beyond each end spring counts with that spring, so an
    opening everywhere gives n·d_s, as a count of springs would.
    """
    g = np.asarray(opening, dtype=float) - tolerance
    n = len(g)
    if n == 0:
        return 0.0
    t0, t1 = _contact_interval(g[:-1], g[1:])
    ends = 0.5 * (float(g[0] > 0.0) + float(g[-1] > 0.0)) if n > 1 else float(g[0] > 0.0)
    return float(spacing * (np.sum(t1 - t0) + ends))


def interpolated_max(values: np.ndarray) -> float:
    """Largest value of a smooth profile sampled on a uniform grid (parabolic vertex).

    The parabola through the largest sample and its two neighbours; its vertex is used when
    it lies within half a spacing of that sample (else, or at an end, the sample itself).
    """
    v = np.asarray(values, dtype=float)
    if len(v) == 0:
        return 0.0
    j = int(np.argmax(v))
    best = float(v[j])
    if 0 < j < len(v) - 1:
        a, b, c = float(v[j - 1]), best, float(v[j + 1])
        curv = a - 2 * b + c
        if curv < 0.0:
            shift = 0.5 * (a - c) / curv
            if abs(shift) <= 0.5:
                best = max(best, b - 0.25 * (a - c) * shift)
    return best


SUBSAMPLES = 16
"""Points per spring spacing at which :func:`smooth_lost_length` reads the cubic spline."""


def _spline_samples(values: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """A natural cubic spline through samples every ``spacing`` m, read ``SUBSAMPLES`` per bay."""
    from scipy.interpolate import CubicSpline  # noqa: PLC0415  (only the linear_gap indices)

    v = np.asarray(values, dtype=float)
    x = spacing * np.arange(len(v))
    fine = np.linspace(x[0], x[-1], (len(v) - 1) * SUBSAMPLES + 1)
    return fine, CubicSpline(x, v, bc_type="natural")(fine)


def smooth_lost_length(opening: np.ndarray, spacing: float, tolerance: float) -> float:
    """Length [m] over which the signed opening exceeds ``tolerance``, edges from a cubic spline.

    Near a contact edge the opening grows like a power of the distance from it (the slab lifts
    off smoothly), so a straight line between two springs puts the tolerance crossing too close
    to the edge (by up to ~0.4 spring spacing at each edge); a cubic spline through the
    openings at the springs finds it to O(d_s⁴). Ends as :func:`interpolated_lost_length`.
    """
    v = np.asarray(opening, dtype=float)
    if len(v) < 4:
        return interpolated_lost_length(v, spacing, tolerance)
    fine, g = _spline_samples(v, spacing)
    inner = interpolated_lost_length(g, spacing / SUBSAMPLES, tolerance)
    # interpolated_lost_length adds half a fine step at each lost end: restore half a bay
    ends = 0.5 * (float(v[0] > tolerance) + float(v[-1] > tolerance))
    fine_ends = 0.5 * (float(g[0] > tolerance) + float(g[-1] > tolerance))
    return float(inner + (ends * spacing - fine_ends * spacing / SUBSAMPLES))


def smooth_max(values: np.ndarray, spacing: float) -> float:
    """Largest value of a smooth profile sampled every ``spacing`` m, from a cubic spline."""
    v = np.asarray(values, dtype=float)
    if len(v) < 4:
        return float(np.max(v)) if len(v) else 0.0
    return float(max(np.max(v), np.max(_spline_samples(v, spacing)[1])))
