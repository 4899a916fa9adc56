# Table 2 of the paper: SINS/BD, SINS/DVL and SINS/BD/DVL, all with the CKF.
extends: base.yaml
name: table2
monte_carlo: 10             # Monte Carlo runs (run indices 0..9); `--set monte_carlo=N` for more
filter: {kind: ckf}
paper: {table: Table 2, figure: Figure 5}   # where the paper prints these rows (shown beside ours)
# what a run does not know, drawn per run from the configured 1-sigma values (navbench.sensors.draws)
monte_carlo_draws: [imu_biases, initial_errors, clock_bias, clock_drift, dvl_scale_factor]
rows:
  - name: SINS/BD
    sensors: [bd]
    paper_max_error_m: {north: 275.1, east: -183.4, position: 219.8}
  - name: SINS/DVL
    sensors: [dvl]
    # SINS/DVL cannot observe position: started from a position fix (docs/model.md), not 0.5 deg off;
    # nor, on the mooring, heading: aligned there first (docs/model.md, "SINS/DVL consistency").
    initial_errors: {lat_deg: 0.0, lon_deg: 0.0}
    alignment: {kind: coarse}
    paper_max_error_m: {north: -314.5, east: -185.9, position: 202.3}
  - name: SINS/BD/DVL
    sensors: [bd, dvl]
    paper_max_error_m: {north: -118.6, east: -98.7, position: 109.1}
