# Maintenance environment v2: a line of K monitored sites sharing possessions, crews and a yearly budget.
# CRTS I track under Zhai's passenger car at 350 km/h, every site with its own coupled vehicle–track model and
# long-term loop on the calibrated default law; one hidden traffic for the whole line; 60 half-year decisions.
# Marks: [S] a cited public source, [A] an assumption. Each stochastic feature has `enabled`; with all of them
# false and the restriction off, a do-nothing episode is K standalone long-term runs.
scenario: flat                 # base scenario: vehicle, track (configs/scenarios)
longterm: default              # calibrated settlement law (configs/longterm/default.yaml: peak, k = 1.412)
n_sites: 6                     # monitored sites on the line [A]; 1–32
zone_length: 50.0              # m, one site's monitored zone (the model's evaluation window) [A]
n_segments: 4                  # maintenance segments per site (12.5 m each) [A]
horizon_years: 30.0            # year, episode length = service life considered [A]
decision_interval_years: 0.5   # year between decisions (60 epochs) [A]
max_interval_years: 1.0        # year, largest settlement iteration (ΔN cap, initial traffic) [A]
settlement_threshold_mm: 0.5   # mm, largest settlement increment per iteration [A] (coarser than v1: K models per step)
site_mix:                      # relative weights of the site types, drawn per site and episode [A]
  embankment: 0.4
  soft_spot: 0.2
  stable: 0.25
  transition: 0.15
site_types:                    # initial condition of each type, drawn at reset [A]
  embankment:                  # v1's embankment weak zone: a cosine trough over weaker soil
    draws:
      amplitude_mm: {low: 5.0, high: 20.0}
      wavelength: {low: 10.0, high: 30.0}
      centre_offset: {low: -5.0, high: 5.0}
      strength_scale: {low: 0.8, high: 1.25}
      weak_zone_ratio: {low: 0.5, high: 0.85}
    event_rate_per_year: 0.15  # 1/year, settlement events in the site's zone
  soft_spot:                   # a small trough on soft, event-prone soil
    draws:
      amplitude_mm: {low: 1.0, high: 5.0}
      wavelength: {low: 10.0, high: 30.0}
      centre_offset: {low: -5.0, high: 5.0}
      strength_scale: {low: 0.8, high: 1.25}
      weak_zone_ratio: {low: 0.5, high: 0.85}
    event_rate_per_year: 0.6
  stable:                      # a well-built section: small trough, strong subgrade, rare events
    draws:
      amplitude_mm: {low: 0.0, high: 3.0}
      wavelength: {low: 10.0, high: 30.0}
      centre_offset: {low: -5.0, high: 5.0}
      strength_scale: {low: 1.0, high: 1.5}
      weak_zone_ratio: {low: 0.85, high: 1.0}
    event_rate_per_year: 0.03
  transition:                  # subgrade–structure transition: a settlement step over a few metres
    draws:
      amplitude_mm: {low: 0.0, high: 0.0}       # no trough: the step is the initial condition
      wavelength: {low: 10.0, high: 30.0}
      centre_offset: {low: -5.0, high: 5.0}     # position of the step's middle from the zone's centre
      strength_scale: {low: 0.8, high: 1.25}
      weak_zone_ratio: {low: 0.5, high: 0.85}   # soil on the embankment side of the step / the structure's
    event_rate_per_year: 0.1
    step_mm: {low: 3.0, high: 10.0}             # settlement of the embankment side at opening
    ramp_m: {low: 2.0, high: 6.0}               # length of the (cosine) ramp between the two levels
    stiffness_ratio: {low: 2.0, high: 5.0}      # [A] support stiffness, structure side / embankment side (same ramp)
traffic:                       # hidden, one for the line, drawn per episode: passes/year n0·s·(1+g)^t [A]
  enabled: true
  volume_scale: {low: 0.7, high: 1.3}
  growth_per_year: {low: 0.0, high: 0.03}
events:                        # shape of the settlement events (their rate is the site type's) [A]
  enabled: true
  wavelength_min_m: 4.0
  wavelength_max_m: 20.0
  depth_min_mm: 2.0
  depth_max_mm: 15.0
  tau_min_months: 1.0
  tau_max_months: 12.0
measurement:                   # track recording car [A]
  enabled: true
  noise_mm: 0.3
grout_lift:                    # injection under the concrete layer [A]
  max_lift_mm: 10.0
  run_off_mm_per_m: 5.0
reshim_threshold_mm: 1.0       # mm, a re-shim recipe re-shims the site's segments measured beyond this [A]
resources:
  capacity_sites: 2            # sites one possession's crews can treat (a night window) [A]
  budget_per_year: 60000.0     # works (mobilisation + work) per calendar year, renewed each year; null: none [A]
limits:                        # management limits, graded; levels of the Chinese dynamic management values [A]
  # TG/GW 115-2012 (high-speed ballastless track maintenance rules), 250 (excl.)–350 km/h class: the values
  # and level names commonly quoted for its graded table (I routine, II comfort, III temporary repair, IV speed
  # restriction); the table itself was not read [A]. The env reads the level on the measured 10 m mid-chord
  # offset, a proxy for the rules' 1.5–42 m band [A]. EN 13848-5 fixes immediate-action limits and only
  # considers the other levels [S]; its values were not read.
  level_alert_mm: 4.0          # mm, level I (routine maintenance) [A]
  level_intervention_mm: 6.0   # mm, level II (comfort; level III, temporary repair, is 8 mm) [A]
  level_immediate_mm: 10.0     # mm, level IV (speed restriction): past it, restricted until treated [A]
  carbody_alert_ms2: 1.0       # m/s², car-body vertical acceleration of the last pass, level I [A]
  carbody_intervention_ms2: 1.5  # m/s², level II [A]
  carbody_immediate_ms2: 2.5   # m/s², level IV [A]
restriction:                   # temporary speed restriction of a site past an immediate-action limit
  enabled: true                # immediate-action limits are safety limits (EN 13848-5) and restrictions keep use safe [S]
  restricted_speed_kmh: 200.0  # km/h, the site's passes run at this speed until it is treated [A] (not sourced)
costs:                         # one currency unit [A]
  possession: 20000.0          # per possession of the line (night window), with or without work
  mobilisation: 3000.0         # per site treated under a possession
  inspection: 4000.0           # per gap survey of the whole line (campaign = 1)
  fastener_adjustment: 60.0    # per fastener re-shimmed and rail (both rails counted)
  grout_per_m3: 3000.0         # per m³ of gap grout
  lift_per_m3: 3000.0          # per m³ of lifting grout
  lift_per_m: 500.0            # per metre of track lifted
  ride_quality_per_pass: 0.01  # per vehicle pass and site × (car-body acceleration / comfort limit)²
  delay_per_train: 225.0       # per train and restricted site: 0.97 min lost × 232 per train-minute, see below
  # 0.97 min: braking 350 → 200 km/h at 0.5 m/s² + re-acceleration at 0.3 m/s² + 1 km restricted with a 400 m
  # train (58 s) [A inputs; measured TSR losses are up to ≈ 60 s per train [S]]; 232 per train-minute: £25.81 per
  # delay minute (Network Rail Schedule 8, CP7, 2022-23 prices) [S] at £1 = 9 units [A]
  safety_penalty: 1.0e+6       # once, when a restricted site's wheel-unloading rate exceeds its limit
safety:
  unloading_rate_limit: 0.8    # [A] Chinese practice
  comfort_acceleration: 1.3    # m/s² [A] Chinese practice
reward_scale: 1.0e-4           # reward = −cost × scale
