# A long run of three laps round the arena (issue 12): 69 stops, the odometry's drift and
# slip accumulating (about 0.5-1.5 m off after the laps), every place revisited once per lap.
# The scanner is coarser (1° steps at 10 Hz, about 20k beams per stop instead of 120k) so a
# run simulates and maps in well under a minute on two cores; tests/mapping's multi-lap test
# and `bench_sim_laps 3 N 1 2 pairwise coarse` use the same settings (docs/mapping.md,
# "Simulated multi-lap run").
# rescuemap simulate --out DIR --profile profiles/sim-laps.yaml
scanner:
  step_deg: 1.0
  scan_rate_hz: 10
path:
  laps: 3
