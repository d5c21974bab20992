# Full-fidelity numerics: the paper's 200 m model at Zhai's usual time step (physics/README.md §3).
# Mode counts and spring spacing are accuracy choices [A] to be fixed by a convergence study.
name: full
time_step: 1.0e-4                # s, Zhai explicit two-step method [S] two public codes
rail_modes_per_fastener: 1.0     # rail modes per fastener [A] physics/README.md §3: ≈ one per fastener cures the too-stiff rail of half as many
slab_modes_per_metre: 0.5        # 1/m, concrete-layer modes per metre of beam [A] convergence choice
subgrade_springs_per_bay: 1      # subgrade springs per fastener bay (integer) [A] convergence choice
track_length: 200.0              # m, beam length [S] paper's 200 m model
boundary_margin: 10.0            # m, wheel to beam end at start and finish [A]
run_in: 20.0                     # m, travel of every wheelset before the evaluation window [A]
window_padding: 10.0             # m, window beyond the settlement wave (only when track_length is null) [A]
record_every: 10                 # steps, history decimation (integer) [A]
