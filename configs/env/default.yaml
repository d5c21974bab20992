# Maintenance environment v0: a cosine settlement drawn per episode, 30 years, 8 segments.
# CRTS I track under Zhai's passenger car at 350 km/h.
# Every cost figure is an assumption [A]: no public source was found (track_env/physics/README.md §5).
scenario: flat                 # base scenario: vehicle, track, long-term law (configs/scenarios)
longterm: env_v1               # long-term law frozen with this env id (configs/longterm/env_v1.yaml); null: the scenario's
zone_length: 50.0             # m, monitored zone (the model's evaluation window); the model adds margins and run-in [A]
n_segments: 8                  # maintenance segments over the monitored zone (≈ 6 m each) [A]
horizon_years: 30.0            # year, episode length [A]
max_interval_years: 1.0        # year, longest interval between decisions [A]
settlement_threshold_mm: 0.2   # mm, largest settlement increment per step (track_env/physics/README.md §1: 0.1–0.2; halving changes results < 2 %) [A]
draws:                         # initial condition drawn at reset with self.np_random [A]
  amplitude_mm: {low: 5.0, high: 20.0}
  wavelength: {low: 10.0, high: 30.0}
  centre_offset: {low: -5.0, high: 5.0}
  strength_scale: {low: 0.8, high: 1.25}
  weak_zone_ratio: {low: 0.5, high: 0.85}   # soil strength at the trough / elsewhere: the weak zone keeps settling after repairs [A]
  irregularity: false
costs:
  fastener_adjustment: 60.0    # per fastener re-shimmed, both rails counted [A]
  grout_per_m3: 3000.0         # per m³ of grout injected [A]
  possession: 20000.0          # per decision step with any work: possession + mobilisation [A]
  ride_quality_per_pass: 0.01  # per vehicle pass × (car-body acceleration / comfort limit)² [A]
  safety_penalty: 1.0e+6       # once, when the wheel-unloading rate exceeds its limit [A]
safety:
  unloading_rate_limit: 0.8    # [A] Chinese practice (track_env/physics/README.md §5)
  comfort_acceleration: 1.3    # m/s² [A] Chinese practice (track_env/physics/README.md §5)
reward_scale: 1.0e-4           # reward = −cost × scale
