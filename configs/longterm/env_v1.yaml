# Long-term settlement law of the maintenance envs v0 and v1 (frozen with their ids).
# An env id promises the same dynamics: the surrogate's training states, the tuned rules and the
# learned policies of v1 were all made under this law. It was the physics default before issue
# 12: cyclic-amplitude stress, static strengths as chosen (strength_scale 1, not calibrated).
# The physics default (default.yaml) is this file with the calibrated peak measure; a v2 env
# would move to it.
# Soil parameters a, b, m are Li & Selig (1996) [S] for the soil class named; which class stands
# for which layer and every static strength σ_s are assumptions [A] chosen so that a flat track
# stays well inside the 15 mm post-construction design limit [S] over a 100-year design life.
name: env_v1
settlement:
  stress_measure: amplitude      # max − min subgrade contact pressure of a pass [A] (the cyclic part)
  attenuation: boussinesq_rectangles  # each spring loads a B × d_s rectangle of a Boussinesq half-space [S] (Holl); stresses superpose
  load_width: null               # m; null = supporting-layer width (3.4 m)
  layers:                        # top down; thicknesses [A] (Chinese HSR subgrade, physics/README.md §4)
    - name: surface layer (graded crushed stone)
      thickness: 0.4             # m [A]
      a: 0.64                    # % [S] Li & Selig ML (a granular layer has no published set) [A]
      b: 0.10                    # [S] Li & Selig ML
      m: 1.7                     # [S] Li & Selig ML
      static_strength: 5.0e+5    # Pa [A]
      sublayers: 2
    - name: bottom layer (A/B-group fill)
      thickness: 2.3             # m [A]
      a: 1.1                     # % [S] Li & Selig CL
      b: 0.16                    # [S] Li & Selig CL
      m: 2.0                     # [S] Li & Selig CL
      static_strength: 2.5e+5    # Pa [A]
      sublayers: 4
    - name: embankment fill
      thickness: 3.0             # m [A]
      a: 1.2                     # % [S] Li & Selig CH
      b: 0.18                    # [S] Li & Selig CH
      m: 2.4                     # [S] Li & Selig CH
      static_strength: 1.5e+5    # Pa [A]
      sublayers: 4
traffic:
  trains_per_day: 120            # 1/day [A] one track of a busy line
  vehicles_per_train: 16         # [A] CRH 16-car set
  load_cycles_per_vehicle: 2     # [A] one subgrade pressure pulse per bogie (the stiff slab merges the two axles)
  days_per_year: 365
loop:
  threshold_mm: 0.1              # mm, largest settlement increment per iteration [A] (physics/README.md §1: 0.1–0.2)
  min_passes: 1.0e-12            # vehicle passes per iteration, lower bound. Fractional on purpose: with b ≈ 0.1 even 1e-4 passes gives 4× the threshold under a gap edge, so resolving the first cycles needs ΔN ≪ 1 (a numerical device; the final state is unchanged)
  max_passes: 7.0e+5             # vehicle passes per iteration, upper bound (≈ 1 year)
  horizon_years: 30              # years [A]
  max_iterations: 5000
