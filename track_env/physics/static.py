"""Static equilibrium of the track (and vehicle at rest) with non-tension subgrade.

Solves, in modal coordinates q = [q_r, q_b] (accelerations and velocities zero),

    K q + Y_sᵀ k_s (Y_s q_b − s)₊ = C − k_p Bᵀ h + Σ_j P_j Y_r(x_wj)

where K holds the beams' modal stiffness and the fastener springs (B q = z_r − z_b at the
fasteners), C the self-weight loads, h the shims and P_j point loads on the rail. The
compression-only subgrade makes it piecewise linear; a semi-smooth Newton (primal active-set)
iteration solves it exactly: guess the springs in contact, solve the linear system, update the
contact set from the new slab position, and stop when the set no longer changes.

With ``numerics.subgrade_contact: linear_gap`` the term Y_sᵀ k_s (Y_s q_b − s)₊ becomes the
gradient of the contact energy of :mod:`~track_env.physics.subgrade_contact` (pressure
integrated over each spring's tributary length, the gap linear between springs): still convex,
but only C¹, so a damped Newton iteration with its exact tridiagonal tangent replaces the
active-set loop (:meth:`StaticSolver._solve_linear_gap`).

The vehicle is statically determinate, so its wheel loads are its weight share whatever the
track does; its DOFs then follow from the suspension and Hertz deflections.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy.linalg.lapack import dposv, dpotrs

from track_env.physics.contact import hertz_compression
from track_env.physics.model import Model
from track_env.physics.params import GRAVITY
from track_env.physics.subgrade_contact import static_forces_and_tangent

MAX_ACTIVE_SET_ITERATIONS = 200
NEWTON_TOLERANCE = 1e-12
"""``linear_gap`` contact: Newton stops when its step is below this share of max |q_b|."""
ROUND_OFF_FLOOR = 1e-8
"""``linear_gap`` contact: a Newton step the energy cannot resolve ends the solve below this."""
TIE_TOLERANCE = 1e-12
"""Compression [m] within which a spring counts as exactly on the contact boundary."""


class StaticSolveError(RuntimeError):
    """The active-set iteration did not settle on a contact set."""


# The active-set loop solves small dense systems many times per pass, where most of
# scipy.linalg.solve's / cho_solve's time is input checking: LAPACK is called directly. The
# inputs are finite (checked once per solve) and the matrices symmetric positive definite
# by construction, so the checks only matter for the errors below.


def _solve_pos(k: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve k x = rhs for a symmetric positive definite k (Cholesky, upper triangle).

    The upper triangle is the one ``scipy.linalg.solve(k, rhs, assume_a="pos")`` uses, so
    the result is the same bit for bit.

    Raises:
        numpy.linalg.LinAlgError: k is not positive definite (as scipy.linalg.solve).
    """
    _, x, info = dposv(k, rhs)
    if info > 0:
        raise np.linalg.LinAlgError(
            f"static contact system ({k.shape[0]} slab modes) is not positive definite: "
            f"its leading minor of order {info} is not positive (LAPACK dposv)"
        )
    if info < 0:
        raise ValueError(f"illegal value in argument {-info} of LAPACK dposv")
    return x


def _cho_solve(chol: tuple[np.ndarray, bool], rhs: np.ndarray) -> np.ndarray:
    """Solve A x = rhs from A's ``scipy.linalg.cho_factor`` (as ``scipy.linalg.cho_solve``)."""
    x, info = dpotrs(chol[0], rhs, lower=chol[1])
    if info != 0:
        raise ValueError(f"illegal value in argument {-info} of LAPACK dpotrs")
    return x


@dataclass(frozen=True, eq=False)
class StaticState:
    """Static equilibrium (downward positive displacements, SI units).

    Attributes:
        rail_modal: rail modal coordinates q_r.
        slab_modal: concrete-layer modal coordinates q_b.
        vehicle: the 10 vehicle DOFs (zeros when no vehicle is on the track).
        rail_displacement: rail at the fasteners [m].
        slab_displacement: concrete layer at the subgrade springs [m].
        fastener_force: fastener compression forces [N].
        subgrade_force: subgrade spring forces [N] (≥ 0).
        gap: gap between the concrete layer and the settled subgrade [m] (≥ 0).
        wheel_loads: static wheel–rail forces of the four wheelsets [N] (zeros without vehicle).
        iterations: active-set iterations used.
    """

    rail_modal: np.ndarray
    slab_modal: np.ndarray
    vehicle: np.ndarray
    rail_displacement: np.ndarray
    slab_displacement: np.ndarray
    fastener_force: np.ndarray
    subgrade_force: np.ndarray
    gap: np.ndarray
    wheel_loads: np.ndarray
    iterations: int

    @property
    def in_contact(self) -> np.ndarray:
        """Mask of subgrade springs in contact."""
        return self.gap <= 0.0


class StaticSolver:
    """Dense static solver for one :class:`Model` (matrices built once, reused per call)."""

    def __init__(self, model: Model) -> None:
        self.model = model
        lay = model.layout
        self.yr_f = model.rail_shapes(lay.fastener_x)
        self.yb_f = model.slab_shapes(lay.fastener_x)
        self.yb_s = model.slab_shapes(lay.spring_x)
        b = np.hstack([self.yr_f, -self.yb_f])
        self.b = b
        n_r = lay.rail_modes
        k_lin = model.fastener_k * (b.T @ b)
        k_lin[np.diag_indices(n_r)] += model.rail_omega2
        idx = np.arange(n_r, n_r + lay.slab_modes)
        k_lin[idx, idx] += model.slab_omega2
        self.weight = np.concatenate([model.rail_weight, model.slab_weight])
        # The contact set only touches the slab block: eliminate the rail once (Schur
        # complement), so each active-set iteration solves a slab-sized system.
        self._rail_chol = scipy.linalg.cho_factor(k_lin[:n_r, :n_r])
        self._k_br = np.ascontiguousarray(k_lin[n_r:, :n_r])  # own memory: see settlement.py
        self._rail_from_slab = scipy.linalg.cho_solve(self._rail_chol, k_lin[:n_r, n_r:])
        self._schur = k_lin[n_r:, n_r:] - self._k_br @ self._rail_from_slab
        self._last_active: np.ndarray | None = None  # warm start only; the solution is unique
        self.linear_gap = model.config.numerics.subgrade_contact == "linear_gap"
        self._full_contact_hessian: np.ndarray | None = None  # linear_gap: built on first use

    def solve(
        self,
        settlement: np.ndarray,
        shims: np.ndarray,
        loads_x: np.ndarray | None = None,
        loads: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, int]:
        """Modal coordinates (q_r, q_b) and iterations for point loads ``loads`` [N] at ``loads_x``.

        The problem minimises a strictly convex, piecewise quadratic energy, so its solution
        is unique; the last contact set found only serves as a warm start. Newton steps on the
        contact set are damped by a backtracking line search on that energy, so the iteration
        cannot cycle when springs sit exactly on the contact boundary (e.g. after grouting).
        """
        m = self.model
        n_r = m.layout.rail_modes
        rhs = self.weight - m.fastener_k * (self.b.T @ shims)
        if loads is not None and len(loads):
            rhs[:n_r] += m.rail_shapes(np.asarray(loads_x)).T @ np.asarray(loads)
        # LAPACK does not check its inputs (scipy did): NaN or inf would propagate silently
        if not (np.isfinite(rhs).all() and np.isfinite(settlement).all()):
            raise ValueError(
                "static solve: settlement, shims and point loads must be finite "
                "(got NaN or inf); allowed: finite values in m and N"
            )
        rail_part = _cho_solve(self._rail_chol, rhs[:n_r])
        slab_rhs = rhs[n_r:] - self._k_br @ rail_part
        k_s = m.spring_k
        y = self.yb_s
        if self.linear_gap:
            q_b, it = self._solve_linear_gap(slab_rhs, settlement)
            return rail_part - self._rail_from_slab @ q_b, q_b, it
        k_j = None if m.spring_factor is None else m.spring_stiffness  # a stiffness profile

        def solve_active(active: np.ndarray) -> np.ndarray:
            ya = y[active]
            if k_j is None:  # uniform: the scalar path, bit for bit
                k = self._schur + k_s * (ya.T @ ya)
                rhs_a = slab_rhs + k_s * (ya.T @ settlement[active])
            else:
                ka = k_j[active]
                k = self._schur + ya.T @ (ka[:, None] * ya)
                rhs_a = slab_rhs + ya.T @ (ka * settlement[active])
            return _solve_pos(k, rhs_a)

        def energy(q: np.ndarray) -> float:
            r = np.maximum(y @ q - settlement, 0.0)
            contact = k_s * (r @ r) if k_j is None else r @ (k_j * r)
            return 0.5 * q @ (self._schur @ q) - slab_rhs @ q + 0.5 * contact

        active = self._last_active
        if active is None or active.shape != settlement.shape:
            active = np.ones(len(settlement), dtype=bool)
        q_b, exact = solve_active(active), True
        for it in range(1, MAX_ACTIVE_SET_ITERATIONS + 1):
            r = y @ q_b - settlement
            new_active = r > 0.0
            # springs within round-off of the contact boundary carry no force either way
            decided = np.abs(r) > TIE_TOLERANCE
            if np.array_equal(new_active & decided, active & decided):
                if exact:
                    self._last_active = active
                    return rail_part - self._rail_from_slab @ q_b, q_b, it
                q_b, exact = solve_active(active), True  # polish, then check again
                continue
            # Newton step of the semi-smooth problem, damped on the convex energy so that the
            # iteration cannot cycle between contact sets
            target = solve_active(new_active)
            e0, alpha = energy(q_b), 1.0
            while alpha > 1e-12 and energy(q_b + alpha * (target - q_b)) > e0:
                alpha *= 0.5
            if alpha == 1.0:
                q_b, active, exact = target, new_active, True
            else:
                q_b = q_b + alpha * (target - q_b)
                active, exact = y @ q_b - settlement > 0.0, False
        raise StaticSolveError(
            f"no converged contact set in {MAX_ACTIVE_SET_ITERATIONS} iterations"
        )

    def _solve_linear_gap(self, slab_rhs: np.ndarray, settlement: np.ndarray) -> tuple:
        """Slab modal coordinates of the ``linear_gap`` contact, and the Newton iterations.

        Minimises the convex, C¹ energy ½ qᵀ S q − rᵀ q + Φ(Y q − s), Φ the contact energy of
        :func:`~track_env.physics.subgrade_contact.static_forces_and_tangent`, by Newton steps
        with its exact (tridiagonal) contact tangent, damped by an Armijo backtracking on the
        energy. Always starts from full contact, so the result does not depend on earlier
        solves (a warm start would change the last bits).
        """
        uniform = self.model.spring_factor is None
        # a stiffness profile passes k per spring (bays take their springs' mean)
        k_s = self.model.spring_k if uniform else self.model.spring_stiffness
        y = self.yb_s
        schur = self._schur

        def parts(q: np.ndarray) -> tuple:
            f, diag, off, phi = static_forces_and_tangent(k_s, y @ q - settlement)
            energy = 0.5 * q @ (schur @ q) - slab_rhs @ q + phi
            return f, diag, off, energy

        n = len(settlement)
        # full contact: the consistent foundation, a linear solve
        if uniform:
            full_diag = np.full(n, 2.0 * k_s / 3.0)
            full_diag[[0, -1]] = k_s / 3.0 + 0.5 * k_s
            full_off = np.full(max(n - 1, 0), k_s / 6.0)
        else:  # the tangent in full contact, from the contact law itself
            _, full_diag, full_off, _ = static_forces_and_tangent(k_s, np.ones(n))
        if self._full_contact_hessian is None:
            ty = full_diag[:, None] * y
            ty[:-1] += full_off[:, None] * y[1:]
            ty[1:] += full_off[:, None] * y[:-1]
            self._full_contact_hessian = schur + y.T @ ty
        h_full = self._full_contact_hessian

        def hessian(diag: np.ndarray, off: np.ndarray) -> np.ndarray:
            # only the springs next to a bay out of full contact change the tangent: update
            # the full-contact Hessian on those rows (a few percent of them on a settled line)
            d_diag, d_off = diag - full_diag, off - full_off
            changed = d_diag != 0.0
            changed[:-1] |= d_off != 0.0
            changed[1:] |= d_off != 0.0
            rows = np.flatnonzero(changed)
            if len(rows) == 0:
                return h_full.copy()
            ty = d_diag[rows, None] * y[rows]
            up = rows < n - 1
            ty[up] += d_off[rows[up], None] * y[rows[up] + 1]
            down = rows > 0
            ty[down] += d_off[rows[down] - 1, None] * y[rows[down] - 1]
            return h_full + y[rows].T @ ty

        tri_s = full_diag * settlement
        tri_s[:-1] += full_off * settlement[1:]
        tri_s[1:] += full_off * settlement[:-1]
        q = _solve_pos(h_full.copy(), slab_rhs + y.T @ tri_s)
        f, diag, off, energy = parts(q)
        previous = np.inf
        for it in range(1, MAX_ACTIVE_SET_ITERATIONS + 1):
            grad = schur @ q - slab_rhs + y.T @ f
            step = _solve_pos(hessian(diag, off), -grad)
            scale = max(float(np.max(np.abs(q))), 1e-300)
            size = float(np.max(np.abs(step)))
            if size <= NEWTON_TOLERANCE * scale:
                return q + step, it
            if size <= ROUND_OFF_FLOOR * scale and size > 0.5 * previous:
                # Newton converges quadratically until the gradient's round-off stops it: a
                # small step that no longer shrinks is that floor
                return q + step, it
            previous = size
            slope = float(grad @ step)
            alpha = 1.0
            while True:
                trial = q + alpha * step
                f_t, diag_t, off_t, e_t = parts(trial)
                if e_t <= energy + 1e-4 * alpha * slope:
                    break
                if alpha < 1e-6:
                    # the energy no longer resolves the step: at the round-off floor of the
                    # gradient (the wheel loads cancel the track's reactions in it) a step this
                    # small is the answer to the precision the model carries
                    if float(np.max(np.abs(step))) <= ROUND_OFF_FLOOR * scale:
                        return q + step, it
                    break
                alpha *= 0.5
            q, f, diag, off, energy = trial, f_t, diag_t, off_t, e_t
        raise StaticSolveError(
            f"linear_gap contact: Newton did not converge in {MAX_ACTIVE_SET_ITERATIONS} steps"
        )

    def state(
        self,
        settlement: np.ndarray,
        shims: np.ndarray,
        *,
        vehicle_front_x: float | None = None,
        irregularity_at: callable | None = None,
        point_loads: tuple[tuple[float, float], ...] = (),
    ) -> StaticState:
        """Full static state, with the vehicle at rest (front wheelset at ``vehicle_front_x``)."""
        m = self.model
        xs = [x for x, _ in point_loads]
        ps = [p for _, p in point_loads]
        wheel_x = None
        if vehicle_front_x is not None:
            wheel_x = vehicle_front_x + (m.wheel_offsets - m.wheel_offsets[0])
            xs += list(wheel_x)
            ps += [m.static_wheel_load] * 4
        q_r, q_b, its = self.solve(settlement, shims, np.array(xs), np.array(ps))
        z_r = self.yr_f @ q_r
        z_bf = self.yb_f @ q_b
        z_b = self.yb_s @ q_b
        comp = z_b - settlement
        if self.linear_gap:
            f_s = static_forces_and_tangent(m.spring_stiffness, comp)[0]
        else:
            f_s = m.spring_stiffness * np.maximum(comp, 0.0)
        f_p = m.fastener_k * (z_r - z_bf + shims)
        vehicle = np.zeros(10)
        wheel_loads = np.zeros(4)
        if wheel_x is not None:
            eta = irregularity_at(wheel_x) if irregularity_at is not None else np.zeros(4)
            vehicle = self._vehicle_at_rest(q_r, wheel_x, eta)
            wheel_loads[:] = m.static_wheel_load
        return StaticState(
            rail_modal=q_r,
            slab_modal=q_b,
            vehicle=vehicle,
            rail_displacement=z_r,
            slab_displacement=z_b,
            fastener_force=f_p,
            subgrade_force=f_s,
            gap=np.maximum(-comp, 0.0),
            wheel_loads=wheel_loads,
            iterations=its,
        )

    def _vehicle_at_rest(self, q_r: np.ndarray, wheel_x: np.ndarray, eta: np.ndarray) -> np.ndarray:
        m = self.model
        mass = m.vehicle_mass
        p0 = m.static_wheel_load
        z_rail = m.rail_shapes(wheel_x) @ q_r
        z_w = z_rail + eta + hertz_compression(p0, m.hertz_g)
        primary = (p0 - mass[6] * GRAVITY) / m.primary_k
        secondary = (mass[0] * GRAVITY / 2) / m.secondary_k
        lt, lc = m.half_wheelbase, m.half_bogie_spacing
        x = np.zeros(10)
        x[6:10] = z_w
        for i in range(2):
            front, rear = z_w[2 * i], z_w[2 * i + 1]
            x[2 + 2 * i] = 0.5 * (front + rear) + primary
            x[3 + 2 * i] = (front - rear) / (2 * lt)
        x[0] = 0.5 * (x[2] + x[4]) + secondary
        x[1] = (x[2] - x[4]) / (2 * lc)
        return x
