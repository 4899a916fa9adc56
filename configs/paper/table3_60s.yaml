# Table 3 scored from 60 s (the convergence transient, where the CKF's edge over the EKF lives)
# beside table3.yaml's 900 s, with the traditional EKF linearised at zero error (ekf_linear,
# docs/filters.md) as a third row. The EKF and CKF rows are table3's configs but for the scoring.
extends: table3.yaml
name: table3-from-60s
metrics: {eval_start_s: 60.0}
paper:
  table: Table 3
  figure: Figure 6
  note: "Scored from 60 s instead of 900 s. EKF (linearised) is filter.kind ekf_linear: F and H at zero error, closed loop like the others."
rows:
  - name: EKF
    filter: {kind: ekf}
    paper_max_error_m: {north: -384.4, east: -255.0, position: 284.5}
  - name: EKF (linearised)
    filter: {kind: ekf_linear}
  - name: CKF
    filter: {kind: ckf}
    paper_max_error_m: {north: -118.6, east: -98.7, position: 109.1}
