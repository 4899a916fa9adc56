# The claim of Table 3 at 30 deg of initial azimuth error only, EKF against CKF (closed loop):
# filters_paired.yaml's two rows that the README's claim compares, on the same 30 paired runs a
# point (the same seed, so the same draws as filters_paired.yaml's runs at 30 deg; --reuse copies
# them either way). 2 rows x 2 points x 30 runs = 120 runs (62 min on one worker with other jobs on the cores).
#   P="initial_errors.phi_z_deg=30.0, monte_carlo_draws=['imu_biases', 'clock_bias', 'clock_drift', 'dvl_scale_factor']"
#   navbench compare "DIR::EKF $P" "DIR::CKF $P"            # the fixed 30 deg point
extends: filters_paired.yaml
name: hyp-filters-paired-30deg
rows:
  - name: EKF
    filter: {kind: ekf}
    paper_max_error_m: {north: -384.4, east: -255.0, position: 284.5}
  - name: CKF
    filter: {kind: ckf}
    paper_max_error_m: {north: -118.6, east: -98.7, position: 109.1}
sweep:
  grid:
    initial_errors.phi_z_deg: [30.0]
    monte_carlo_draws: [[imu_biases, initial_errors, clock_bias, clock_drift, dvl_scale_factor],  # table3's
                        [imu_biases, clock_bias, clock_drift, dvl_scale_factor]]
