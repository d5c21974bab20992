# Surrogate numerics: the fast preset with the dynamic pass replaced by the learned surrogate (track_env/surrogate, weights/v1.md); static state exact.
# The mode count is the most that is stable at 2e-4 s. All [A].
name: surrogate
time_step: 2.0e-4                # s [A] (2 × the [S] 1e-4 s); stable with the mode count below (ω·Δt ≈ 1.84 < 1.9)
rail_modes_per_fastener: 0.7     # rail modes per fastener [A]: 0.5 (VTCD code) is ~10 % too stiff (physics/README.md §3); 0.7 is within 2 % of full (scripts/benchmark_pass.py)
slab_modes_per_metre: 0.5        # 1/m, concrete-layer modes per metre of beam [A]
subgrade_springs_per_bay: 1      # subgrade springs per fastener bay (integer) [A]
track_length: null               # m; null = just long enough for margins, run-in and window, plus one bay to place the default wave on the fastener grid as in full (layout.default_wave_centre) [A]
boundary_margin: 4.0             # m, wheel to beam end at start and finish [A]
run_in: 5.0                      # m, travel of every wheelset before the evaluation window [A] (leaves a ±0.5 kN start-up wobble at the window start, < 1 % of the wheel load)
window_padding: 10.0             # m, window beyond the settlement wave [A]; long-term changes reach ~7 m beyond a 10 m wave (less padding truncates them)
record_every: 5                  # steps, history decimation (integer) [A]
pass_model: surrogate            # entry point track_env.pass_models (track_env/surrogate/pass_model.py); the physics runs states outside the training ranges
pass_model_file: null           # weights file; null = track_env/surrogate/weights/v1.pt (the committed model)
audit_every: 0                   # passes; k > 0 also runs the physics every k-th surrogate pass and records the error (SurrogatePassModel.audits)
verify_unloading_above: 0.4      # a pass predicted at this wheel-unloading rate or more runs the physics instead (the env safety limit is 0.8; the network under-predicts near it: of the 187 samples above 0.8 in all splits of the four data folders of weights/v1.pt one, unseen, is predicted below 0.4 (0.363; 0.35 misses none, at 1.6–2× the verified passes); 0.4–7.3 % of a split's samples are predicted ≥ 0.4; scripts/surrogate_guard.py) [A]
