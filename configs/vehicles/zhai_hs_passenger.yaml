# Zhai's high-speed passenger car, full vehicle (four axles), vertical 10-DOF model.
# Source of every value [S]: Zhai, "Vehicle–Track Coupled Dynamics", appendix, as transcribed in
# the public code 2099193635/VTCM_simulation, configs/standard/vehicle_params.yaml (physics/README.md §2).
# The simulation uses the half-vehicle on one rail: half the masses and
# inertias, the springs of one side. Write exponents with a dot and a sign (4.0e+7): PyYAML
# reads 4.0e7 as text.
name: zhai_hs_passenger
source: "Zhai, Vehicle-Track Coupled Dynamics, appendix (high-speed passenger car), via VTCM_simulation [S]"
carbody_mass: 34000.0            # kg, M_c [S] Zhai appendix
carbody_pitch_inertia: 2.277e+6  # kg·m², J_c [S] Zhai appendix
bogie_mass: 3000.0               # kg, M_t per bogie [S] Zhai appendix
bogie_pitch_inertia: 2710.0      # kg·m², J_t per bogie [S] Zhai appendix
wheelset_mass: 1400.0            # kg, M_w per wheelset [S] Zhai appendix
primary_stiffness: 0.55e+6       # N/m, K_pz per axle box [S] Zhai appendix
primary_damping: 6.0e+3          # N·s/m, C_pz per axle box [S] Zhai appendix
secondary_stiffness: 0.4e+6      # N/m, K_sz per bogie side [S] Zhai appendix
secondary_damping: 80.0e+3       # N·s/m, C_sz per bogie side [S] Zhai appendix
half_bogie_spacing: 9.0          # m, l_c [S] Zhai appendix
half_wheelbase: 1.2              # m, l_t [S] Zhai appendix
wheel_radius: 0.4575             # m, R [S] Zhai appendix
