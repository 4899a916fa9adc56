# Hypothesis: the CKF's 61.6 % edge over "the traditional EKF" (Table 3) lives in the
# transient, with a large initial azimuth error, or with a linearised open-loop EKF. SINS/BD/DVL
# scored from 60 s (not 900 s); the exact-Jacobian EKF, the EKF linearised at zero error
# (ekf_linear) and the CKF, closed and open loop, at 5 and 30 deg initial azimuth error.
# 6 rows x 2 points x 3 Monte Carlo runs = 36 runs.
extends: ../table3.yaml
name: hyp-filters
monte_carlo: 3
log: {mcap: false, rerun: false}   # tables and figures only: no playback logs
metrics: {eval_start_s: 60.0}
paper: {table: Table 3, note: "Scored from 60 s. EKF (linearised) is ekf_linear; open: feedback open loop."}
rows:
  - name: EKF
    filter: {kind: ekf}
    paper_max_error_m: {north: -384.4, east: -255.0, position: 284.5}
  - name: EKF (linearised)
    filter: {kind: ekf_linear}
    paper_max_error_m: {north: -384.4, east: -255.0, position: 284.5}
  - name: CKF
    filter: {kind: ckf}
    paper_max_error_m: {north: -118.6, east: -98.7, position: 109.1}
  - name: EKF open
    filter: {kind: ekf, feedback: open}
    paper_max_error_m: {north: -384.4, east: -255.0, position: 284.5}
  - name: EKF (linearised) open
    filter: {kind: ekf_linear, feedback: open}
    paper_max_error_m: {north: -384.4, east: -255.0, position: 284.5}
  - name: CKF open
    filter: {kind: ckf, feedback: open}
    paper_max_error_m: {north: -118.6, east: -98.7, position: 109.1}
sweep:
  grid:
    initial_errors.phi_z_deg: [5.0, 30.0]
