# CRH380A-type EMU car, full vehicle (four axles), vertical 10-DOF model, linearised suspension.
# Source of every value [S]: a public MATLAB parameter file of a CRH380A-type set (physics/README.md §2).
# The simulation uses the half-vehicle on one rail. Write exponents with a
# dot and a sign (1.176e+6): PyYAML reads 1.176e6 as text.
name: crh380a
source: "CRH380A-type set, public MATLAB parameter file, linearised [S]"
carbody_mass: 40840.0            # kg, M_c [S] CRH380A parameter file
carbody_pitch_inertia: 1.666e+6  # kg·m², J_c [S] CRH380A parameter file
bogie_mass: 2280.0               # kg, M_t per bogie [S] CRH380A parameter file
bogie_pitch_inertia: 1249.0      # kg·m², J_t per bogie [S] CRH380A parameter file
wheelset_mass: 1901.8            # kg, M_w per wheelset [S] CRH380A parameter file
primary_stiffness: 1.176e+6      # N/m, K_pz per axle box [S] CRH380A parameter file
primary_damping: 1.0e+4          # N·s/m, C_pz per axle box [S] CRH380A parameter file
secondary_stiffness: 0.26e+6     # N/m, K_sz per bogie side [S] CRH380A parameter file
secondary_damping: 40.0e+3       # N·s/m, C_sz per bogie side [S] CRH380A parameter file
half_bogie_spacing: 8.75         # m, l_c [S] CRH380A parameter file
half_wheelbase: 1.25             # m, l_t [S] CRH380A parameter file
wheel_radius: 0.43               # m, R [S] CRH380A parameter file
