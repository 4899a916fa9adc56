# SINS/DVL consistency (issue 20 item 3; docs/model.md, "SINS/DVL consistency"): Table 2's
# SINS/DVL row (CKF), with the DVL's heading term linearised at the corrected SINS velocity
# (eq. 10 as printed) or at the DVL's measured velocity, started from the configured initial
# errors or aligned on the mooring (alignment.kind coarse), on the same draws.
# 1 row x 4 points x 30 Monte Carlo runs = 120 runs of 10,800 s.
extends: table2.yaml
name: sins-dvl-consistency
monte_carlo: 30
log: {mcap: false, rerun: false}   # tables and figures only: no playback logs
sensors: [dvl]
initial_errors: {lat_deg: 0.0, lon_deg: 0.0}   # from a position fix, as Table 2's row
paper: {table: Table 2, note: "SINS/DVL from a position fix; dvl.heading_linearisation: the velocity the heading error turns; alignment.kind: the start (docs/model.md)."}
rows:
  - name: CKF
    filter: {kind: ckf}
    paper_max_error_m: {north: -314.5, east: -185.9, position: 202.3}
sweep:
  grid:
    dvl.heading_linearisation: [estimate, measurement]
    alignment.kind: [none, coarse]
