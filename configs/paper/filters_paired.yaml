# hypotheses/filters.yaml with the paired runs a claim needs (issue 20 item 4): 30 Monte Carlo
# runs a point instead of 3, every row on the same draws (run k: the same seed and run index),
# at 5 and 30 deg of initial azimuth error, drawn per run (Table 3's setting) and fixed (not
# drawn: every initial error at its configured value, the rest drawn as in Table 3).
# The drawn points are read stratified by the run's drawn |phi_z0| (navbench compare ...
# --strata initial_errors.phi_z_deg=10,30; the same draw for every row): at 30 deg and seed 2014,
# |phi_z0| < 10 deg in runs 0 2 6 7 10 28, 10-30 deg in 8 9 12 18 19 23 24 25 26, >= 30 deg in
# the other 15 (run 1: 49.2 deg); the fixed 30 deg point is "at 30 deg" exactly.
# 6 rows x 4 points x 30 runs = 720 runs; not in `make hypotheses`. Compare two rows of one point with
#   P="initial_errors.phi_z_deg=30.0, monte_carlo_draws=['imu_biases', 'clock_bias', 'clock_drift', 'dvl_scale_factor']"
#   navbench compare "DIR::EKF $P" "DIR::CKF $P"            # the fixed 30 deg point
#   P="initial_errors.phi_z_deg=30.0, monte_carlo_draws=['imu_biases', 'initial_errors', 'clock_bias', 'clock_drift', 'dvl_scale_factor']"
#   navbench compare "DIR::EKF $P" "DIR::CKF $P" --strata initial_errors.phi_z_deg=10,30
extends: hypotheses/filters.yaml
name: hyp-filters-paired
monte_carlo: 30
sweep:
  grid:
    initial_errors.phi_z_deg: [5.0, 30.0]
    monte_carlo_draws: [[imu_biases, initial_errors, clock_bias, clock_drift, dvl_scale_factor],  # table3's
                        [imu_biases, clock_bias, clock_drift, dvl_scale_factor]]
