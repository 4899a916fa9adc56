# Table 3 of the paper: SINS/BD/DVL with the traditional EKF against the CKF.
extends: base.yaml
name: table3
monte_carlo: 10             # Monte Carlo runs; the CKF row is table2's SINS/BD/DVL row (run once, copied)
sensors: [bd, dvl]
paper:
  table: Table 3
  figure: Figure 6
  note: "The CKF row is the configuration of Table 2's SINS/BD/DVL row (so are the paper's figures)."
# what a run does not know, drawn per run from the configured 1-sigma values (navbench.sensors.draws)
monte_carlo_draws: [imu_biases, initial_errors, clock_bias, clock_drift, dvl_scale_factor]
rows:
  - name: EKF
    filter: {kind: ekf}
    paper_max_error_m: {north: -384.4, east: -255.0, position: 284.5}
  - name: CKF
    filter: {kind: ckf}
    paper_max_error_m: {north: -118.6, east: -98.7, position: 109.1}
