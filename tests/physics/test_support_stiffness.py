"""A support stiffness that varies along the track (``TrackSystem(support_stiffness=...)``).

Validated against things the model does not share: the closed-form infinite double beam on a
Winkler foundation (far from a stiffness step each side behaves as the infinite track with its
own modulus), a dense finite-difference solve of the discrete track written here, the dense
reference pass, and the literature's observation that a stiffness step raises the dynamic
wheel–rail force.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from track_env.io.config_loader import load_config
from track_env.physics import TrackSystem
from track_env.physics.params import GRAVITY, ConfigError
from track_env.physics.reference import reference_pass
from track_env.physics.stiffness import stiffness_profile
from track_env.studies.settlement_sensitivity.soil_layer import with_subgrade

RATIO = 3.0  # structure side / embankment side
STEP_X = 39.0  # middle of the 78 m fast-numerics beam [m]
RAMP = 2.0  # [m]
P = 100e3  # point load on the rail [N]


def _refined(name: str = "flat", **changes) -> object:
    """Fast numerics with more modes (the static comparisons resolve the rail under a load)."""
    cfg = load_config(name, numerics="fast")
    fields = {"rail_modes_per_fastener": 2.0, "slab_modes_per_metre": 3.0, "time_step": 2e-5}
    return cfg.replace(numerics=dataclasses.replace(cfg.numerics, **{**fields, **changes}))


def _step(system: TrackSystem, ratio: float = RATIO, at: float = STEP_X) -> np.ndarray:
    """Factor ``ratio`` for x < at − RAMP/2, 1 beyond at + RAMP/2, linear between."""
    return stiffness_profile(system.layout.spring_x, [at - RAMP / 2, at + RAMP / 2], [ratio, 1.0])


@pytest.fixture(scope="module")
def stepped() -> TrackSystem:
    system = TrackSystem(_refined())
    system.set_support_stiffness(_step(system))
    return system


# --- the uniform profile ------------------------------------------------------------------


def test_a_profile_of_ones_is_the_uniform_model_bit_for_bit() -> None:
    cfg = load_config("cosine_l20m_a20mm", numerics="fast")
    plain = TrackSystem(cfg)
    ones = TrackSystem(cfg, support_stiffness=np.ones(plain.layout.n_springs))
    a, b = plain.run_pass(n_steps=1500), ones.run_pass(n_steps=1500)
    assert np.array_equal(a.final_state, b.final_state)
    assert a.indices == b.indices
    for key, value in a.envelopes.items():
        assert np.array_equal(value, b.envelopes[key]), key


@pytest.mark.parametrize("contact", ["point", "linear_gap"])
def test_the_array_path_with_ones_matches_the_scalar_path(contact: str) -> None:
    """The per-spring code (forced: a profile that is not all ones elsewhere, set to ones
    inside the model) agrees with the scalar path to round-off in statics and the kernel
    step: the kernel multiplies by 1.0 (exact), the static solve only reorders sums."""
    cfg = load_config("cosine_l20m_a20mm", numerics="fast")
    cfg = cfg.replace(numerics=dataclasses.replace(cfg.numerics, subgrade_contact=contact))
    plain = TrackSystem(cfg)
    forced = TrackSystem(cfg)
    forced.set_support_stiffness(np.full(plain.layout.n_springs, 2.0))
    # the same model with its factor replaced by ones: the array path on the uniform track
    forced.model = dataclasses.replace(forced.model, spring_factor=np.ones(plain.layout.n_springs))
    forced._solver = type(plain._solver)(forced.model)
    s0, s1 = plain.static_state(vehicle_front_x=30.0), forced.static_state(vehicle_front_x=30.0)
    scale = np.max(np.abs(s0.slab_modal))
    np.testing.assert_allclose(s1.slab_modal, s0.slab_modal, rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(s1.subgrade_force, s0.subgrade_force, rtol=0, atol=1e-9 * P)
    a, b = plain.run_pass(n_steps=800), forced.run_pass(n_steps=800)
    scale = np.max(np.abs(a.final_state))
    np.testing.assert_allclose(b.final_state, a.final_state, rtol=0, atol=1e-10 * scale)


def test_a_uniform_factor_is_a_scaled_reaction_modulus() -> None:
    """Factor 2 everywhere = the subgrade's modulus doubled (soil layer included)."""
    base = load_config("cosine_l20m_a20mm", numerics="fast")
    layer = {"contact_model": "soil_layer", "layer_mass_per_area": 500.0}
    for cfg in (base, with_subgrade(base, {**layer, "layer_contact_stiffness_ratio": 3.0})):
        k = cfg.track.subgrade.reaction_modulus
        doubled = TrackSystem(with_subgrade(cfg, {"reaction_modulus": 2.0 * k}))
        factor = TrackSystem(cfg, support_stiffness=np.full(doubled.layout.n_springs, 2.0))
        a, b = doubled.run_pass(n_steps=1500), factor.run_pass(n_steps=1500)
        scale = np.max(np.abs(a.final_state))
        np.testing.assert_allclose(b.final_state, a.final_state, rtol=0, atol=1e-9 * scale)
        assert b.indices["wheel_rail_force_max_kN"] == pytest.approx(
            a.indices["wheel_rail_force_max_kN"], rel=1e-9
        )


def test_bad_profiles_are_refused() -> None:
    system = TrackSystem(load_config("flat", numerics="fast"))
    n = system.layout.n_springs
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        system.set_support_stiffness(np.ones(3))
    with pytest.raises(ValueError, match=r"factor\[5\] = -1"):
        system.set_support_stiffness(np.where(np.arange(n) == 5, -1.0, 1.0))
    with pytest.raises(ValueError, match="increasing"):
        stiffness_profile(system.layout.spring_x, [10.0, 5.0], [2.0, 1.0])
    # 1e3 × the subgrade: the slab on its springs outruns the explicit time step
    with pytest.raises(ConfigError, match="support_stiffness"):
        system.set_support_stiffness(np.full(n, 1e3))


# --- statics against closed forms and an independent solve ---------------------------------


def _infinite_track(cfg, layout, k_winkler: float) -> tuple[float, float]:
    """Rail and slab deflection under a rail load P on the infinite double beam [m].

    Rail (EI_r) on smeared pads k_f = k_p/d over the half slab (EI_b) on a Winkler bed
    k_w [N/m²]; by Fourier transform (Hetényi's beam on an elastic foundation, two layers):
    w(0) = (P/π)∫₀^∞ N(ξ)/D(ξ) dξ, D = (EI_r ξ⁴ + k_f)(EI_b ξ⁴ + k_f + k_w) − k_f²,
    N_rail = EI_b ξ⁴ + k_f + k_w, N_slab = k_f.
    """
    tr = cfg.track
    ei_r, ei_b = tr.rail.bending_stiffness, tr.concrete.bending_stiffness / 2
    k_f = tr.fastener.stiffness / layout.fastener_spacing

    def det(q):
        return (ei_r * q**4 + k_f) * (ei_b * q**4 + k_f + k_winkler) - k_f**2

    rail = scipy.integrate.quad(lambda q: (ei_b * q**4 + k_f + k_winkler) / det(q), 0, np.inf)
    slab = scipy.integrate.quad(lambda q: k_f / det(q), 0, np.inf)
    return P / np.pi * rail[0], P / np.pi * slab[0]


def test_far_from_the_step_each_side_is_its_own_infinite_track(stepped) -> None:
    """Self-weight: w_slab = q/(f·k_w) exactly on an infinite uniform track (measured
    agreement ≤ 4e-5; tolerance 1e-3). A point load 15 m (≥ 9 characteristic lengths) from
    the step: slab deflection within 0.5 % of the double-beam closed form (measured
    ≤ 0.06 %), rail within 1 % (measured 0.45 %: discrete pads vs the smeared ones)."""
    cfg, lay = stepped.config, stepped.layout
    k_w = stepped.model.spring_k / lay.spring_spacing
    q = (cfg.track.rail.mass_per_length + cfg.track.concrete.mass_per_length / 2) * GRAVITY
    base = stepped.static_state()
    for x, factor in ((STEP_X - 15.0, RATIO), (STEP_X + 15.0, 1.0)):
        j = int(np.argmin(np.abs(lay.spring_x - x)))
        assert base.slab_displacement[j] == pytest.approx(q / (factor * k_w), rel=1e-3)
        i = int(np.argmin(np.abs(lay.fastener_x - x)))
        loaded = stepped.static_state(point_loads=((float(lay.fastener_x[i]), P),))
        j = int(np.argmin(np.abs(lay.spring_x - lay.fastener_x[i])))
        rail = loaded.rail_displacement[i] - base.rail_displacement[i]
        slab = loaded.slab_displacement[j] - base.slab_displacement[j]
        want_rail, want_slab = _infinite_track(cfg, lay, factor * k_w)
        assert slab == pytest.approx(want_slab, rel=5e-3), x
        assert rail == pytest.approx(want_rail, rel=1e-2), x


def _finite_difference_track(
    system: TrackSystem, load_x: float, per_bay: int, load: float = P
) -> tuple[np.ndarray, np.ndarray]:
    """Static rail and slab deflection of the discrete track by finite differences [m].

    Written apart from the modal model: two simply supported Euler beams on a node grid of
    h = d_s/per_bay (central differences, ghost nodes w₋₁ = −w₁ at the ends), joined by the
    pads at the fasteners, the slab on its springs with their own stiffness f_j·k_s, self
    weight and the point load P at ``load_x`` (a node). All springs stay in compression.
    """
    cfg, lay, m = system.config, system.layout, system.model
    tr = cfg.track
    h = lay.spring_spacing / per_bay
    n = round(lay.length / h)
    assert abs(n * h - lay.length) < 1e-9

    def bending(ei: float) -> np.ndarray:  # interior nodes 1 … n − 1
        size = n - 1
        d4 = np.zeros((size, size))
        stencil = (1.0, -4.0, 6.0, -4.0, 1.0)
        for i in range(size):
            for off, c in zip(range(-2, 3), stencil, strict=True):
                col = i + off
                if col in (-1, size):  # the supported end nodes, w = 0
                    continue
                if col in (-2, size + 1):  # ghost nodes, added below
                    continue
                d4[i, col] += c
            if i == 0 or i == size - 1:
                d4[i, i] -= 1.0  # zero moment: ghost w₋₁ = −w₁ (stencil weight 1)
        return ei / h**3 * d4

    def node(x: np.ndarray) -> np.ndarray:
        idx = np.rint(np.asarray(x) / h).astype(int) - 1
        assert np.allclose((idx + 1) * h, x)
        return idx

    size = n - 1
    k = np.zeros((2 * size, 2 * size))
    k[:size, :size] = bending(tr.rail.bending_stiffness)
    k[size:, size:] = bending(tr.concrete.bending_stiffness / 2)
    fi, si = node(lay.fastener_x), node(lay.spring_x)
    for a in fi:
        r, b = a, size + a
        k[r, r] += m.fastener_k
        k[b, b] += m.fastener_k
        k[r, b] -= m.fastener_k
        k[b, r] -= m.fastener_k
    k[size + si, size + si] += m.spring_stiffness
    f = np.zeros(2 * size)
    f[:size] = tr.rail.mass_per_length * GRAVITY * h
    f[size:] = tr.concrete.mass_per_length / 2 * GRAVITY * h
    f[node([load_x])[0]] += load
    w = scipy.linalg.solve(k, f, assume_a="pos")
    assert np.all(w[size + si] > 0)  # all springs in compression: the linear solve holds
    return w[fi], w[size + si]


def test_the_step_matches_an_independent_finite_difference_solve(stepped) -> None:
    """Modal model vs finite differences along the whole track, load at the step's middle
    and self weight alone. The difference falls as h² (measured on the rail 2.9 %, 0.80 %,
    0.25 % of its peak at 2, 4, 8 nodes per bay; slab 0.40 %, 0.10 %, 0.03 %): at 8 nodes,
    rail ≤ 0.5 %, slab ≤ 0.1 %, self weight ≤ 0.1 % (measured 0.03 %). The self-weight
    deflection joins the two plateaus q/(f·k_w) with the small decaying overshoot of a beam on
    a modulus step (≈ 0.5 % of the soft level, in both solutions), not a monotone ramp."""
    lay = stepped.layout
    load_x = float(lay.fastener_x[np.argmin(np.abs(lay.fastener_x - STEP_X))])
    rail_fd, slab_fd = _finite_difference_track(stepped, load_x, per_bay=8)
    st = stepped.static_state(point_loads=((load_x, P),))
    err_r = np.max(np.abs(st.rail_displacement - rail_fd)) / np.max(rail_fd)
    err_b = np.max(np.abs(st.slab_displacement - slab_fd)) / np.max(slab_fd)
    assert err_r < 5e-3, f"rail: {err_r:.2e} of its peak"
    assert err_b < 1e-3, f"slab: {err_b:.2e} of its peak"
    _, weight_fd = _finite_difference_track(stepped, load_x, per_bay=8, load=0.0)
    w = stepped.static_state().slab_displacement
    err_w = np.max(np.abs(w - weight_fd)) / np.max(weight_fd)
    assert err_w < 1e-3, f"self weight: {err_w:.2e} of its peak"
    far_stiff, far_soft = (np.argmin(np.abs(lay.spring_x - x)) for x in (24.0, 54.0))
    assert w[far_soft] / w[far_stiff] == pytest.approx(RATIO, rel=1e-3)


# --- the pass: kernel vs the dense reference, and the dynamic force at the step -------------


@pytest.mark.parametrize("contact", ["point", "linear_gap"])
def test_the_kernel_matches_the_dense_reference_over_a_stiffness_step(contact: str) -> None:
    """The tolerances of the uniform kernel-vs-reference tests (test_physics_core.py,
    test_subgrade_contact.py): final state to 1e-10 of its scale, envelopes to 1e-8."""
    cfg = load_config("cosine_l10m_a20mm", numerics="fast")
    cfg = cfg.replace(numerics=dataclasses.replace(cfg.numerics, subgrade_contact=contact))
    system = TrackSystem(cfg)
    centre = 0.5 * sum(system.layout.window)
    system.set_support_stiffness(_step(system, ratio=4.0, at=centre))
    n = 1500 if contact == "point" else 800
    fast = system.run_pass(n_steps=n)
    ref = reference_pass(system, system.config.speed_kmh, n_steps=n)
    scale = np.max(np.abs(ref["final_state"]))
    np.testing.assert_allclose(fast.final_state, ref["final_state"], rtol=0, atol=1e-10 * scale)
    force = fast.envelopes["subgrade_pressure_max_Pa"] * system.model.spring_area
    np.testing.assert_allclose(
        force, ref["subgrade_force_max_N"], rtol=1e-8, atol=1e-8 * force.max()
    )
    np.testing.assert_allclose(
        fast.envelopes["fastener_force_max_N"], ref["fastener_force_max_N"], rtol=1e-8, atol=1e-6
    )


@pytest.mark.parametrize("modulus", [190e6, 50e6])
def test_a_stiffness_step_raises_the_dynamic_wheel_force(modulus: float) -> None:
    """Flat track, 350 km/h, a 3× support stiffness step over 2 m in the window: running
    onto the stiff side raises the peak wheel force, running off it lowers the smallest one
    (the unloading), and the force range grows, relative to the uniform track whose wheel
    force only ripples with the pads. On a concrete slab the subgrade carries the load spread
    over metres, so the effect is small: measured on the default 190 MPa/m subgrade +0.039 kN
    and −0.023 kN (≈ 0.07 % and 0.04 % of the 55.9 kN static load; range +9 % and +17 %),
    on a soft 50 MPa/m embankment +0.21 kN and −0.22 kN (range ×2.4 to ×2.7). Asserted:
    1e-4 of the static load (5.6 N, far above the pass's round-off, cf. the 1e-8 of the
    kernel-vs-reference check) and a range 5 % larger."""
    cfg = with_subgrade(load_config("flat", numerics="fast"), {"reaction_modulus": modulus})
    plain = TrackSystem(cfg)
    uniform = plain.run_pass().indices
    p0 = uniform["static_wheel_load_kN"]
    span = uniform["wheel_rail_force_max_kN"] - uniform["wheel_rail_force_min_kN"]
    centre = 0.5 * sum(plain.layout.window)
    x = plain.layout.spring_x
    ramp = [centre - RAMP / 2, centre + RAMP / 2]  # the vehicle runs toward larger x
    onto = TrackSystem(cfg, support_stiffness=stiffness_profile(x, ramp, [1.0, RATIO]))
    off = TrackSystem(cfg, support_stiffness=stiffness_profile(x, ramp, [RATIO, 1.0]))
    onto, off = onto.run_pass().indices, off.run_pass().indices
    assert onto["wheel_rail_force_max_kN"] > uniform["wheel_rail_force_max_kN"] + 1e-4 * p0
    assert off["wheel_rail_force_min_kN"] < uniform["wheel_rail_force_min_kN"] - 1e-4 * p0
    for run in (onto, off):
        assert run["wheel_rail_force_max_kN"] - run["wheel_rail_force_min_kN"] > 1.05 * span


def test_a_massless_soil_layer_follows_the_winkler_springs_over_a_step() -> None:
    """m_s = 0: the layer is the Winkler spring while in contact, profile included (the
    uniform test's 1 % on the headline indices); the profile changes the layer's pass."""
    cfg = load_config("cosine_l20m_a20mm", numerics="fast")
    layer = with_subgrade(
        cfg,
        {"contact_model": "soil_layer", "layer_mass_per_area": 0.0,
         "layer_contact_stiffness_ratio": 2.0},
    )  # fmt: skip
    probe = TrackSystem(cfg)
    profile = _step(probe, ratio=RATIO, at=0.5 * sum(probe.layout.window))
    winkler = TrackSystem(cfg, support_stiffness=profile).run_pass().indices
    stepped_layer = TrackSystem(layer, support_stiffness=profile).run_pass().indices
    plain_layer = TrackSystem(layer).run_pass().indices
    for key in ("subgrade_stress_max_kPa", "wheel_rail_force_max_kN", "slab_deflection_max_mm"):
        assert stepped_layer[key] == pytest.approx(winkler[key], rel=1e-2), key
    changed = stepped_layer["subgrade_stress_max_kPa"] / plain_layer["subgrade_stress_max_kPa"]
    assert abs(changed - 1.0) > 0.05, changed
