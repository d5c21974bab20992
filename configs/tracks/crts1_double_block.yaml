# CRTS I double-block ballastless track on an earth subgrade (physics/README.md §3).
# Rail and fastener values are per rail; concrete layers and subgrade are full track width (the
# one-rail model takes half of EI, m, k_s, c_s). Marks: [S] public source, [D] derived,
# [A] our assumption. Write exponents with a dot and a sign (4.0e+7): PyYAML reads 4.0e7 as text.
name: crts1_double_block
rail:
  name: CHN60
  youngs_modulus: 2.059e+11      # Pa, E [S] public VTCM configs; standard CHN60 value
  second_moment: 3.217e-5        # m⁴, I [S] public VTCM configs; standard CHN60 value
  mass_per_length: 60.64         # kg/m, m_r [S] public VTCM configs; standard CHN60 value
fastener:
  name: WJ-8
  spacing: 0.65                  # m [S] double-block sleeper spacing 600–650 mm
  stiffness: 4.0e+7              # N/m per rail seat [S] Hindawi SV 2020, MPE 2017 (29–60 MN/m used)
  damping: 5.0e+4                # N·s/m per rail seat [S] Hindawi SV 2020, MPE 2017 (50–75 kN·s/m)
  adjustment_min_mm: -4.0        # mm, lowest height adjustment [S] WJ-7 / WJ-8 range
  adjustment_max_mm: 26.0        # mm, highest height adjustment (shim) [S] WJ-7 / WJ-8 range
  adjustment_step_mm: 1.0        # mm, adjustment increment [S] WJ-7 / WJ-8
concrete:
  # Layers bottom-up, fully bonded transformed section. Equivalent full-track section [D]:
  # EI ≈ 1.08e9 N·m², m ≈ 4370 kg/m.
  layers:
    - name: supporting_layer     # hydraulically bonded supporting layer
      width: 3.4                 # m [A] typical dimension
      thickness: 0.30            # m [A] typical dimension
      youngs_modulus: 1.8e+10    # Pa [S] RHEDA 2000 HBL 17.87 GPa
      density: 2500.0            # kg/m³ [S]
    - name: roadbed_slab         # C40 roadbed slab with the embedded double-block sleepers
      width: 2.8                 # m [A] typical dimension
      thickness: 0.26            # m [A] typical dimension
      youngs_modulus: 3.25e+10   # Pa [S] C40 concrete
      density: 2500.0            # kg/m³ [S]
subgrade:
  name: k30_190
  reaction_modulus: 1.9e+8       # Pa/m, K30 = 190 MPa/m over the supporting-layer width [A]
  damping_per_area: 1.0e+5       # N·s/m³ (per m² of support) [A] order of magnitude only
hertz_coefficient_scale: 1.0     # dimensionless, G = scale·3.86e-8·R^-0.115 m/N^(2/3) [S] Zhai; 1.0 = unscaled
