# Hypothesis: the paper's "Beidou" aiding was a position fix (loosely coupled latitude and
# longitude, e.g. RDSS active positioning at 1 s) rather than pseudo-ranges. SINS/BD is the
# pseudo-range reference; SINS/BDfix and SINS/BDfix/DVL use fixes of 1-sigma bdfix.noise_m per
# axis. 3 rows x 6 points x 3 Monte Carlo runs = 54 runs (the SINS/BD ones run once, the
# others copied: bdfix.noise_m does not change a run without the sensor).
extends: ../table2.yaml
name: hyp-position-fix
monte_carlo: 3
log: {mcap: false, rerun: false}   # tables and figures only: no playback logs
paper: {table: Table 2, note: "SINS/BDfix: Beidou position fixes (bdfix) instead of pseudo-ranges."}
rows:
  - name: SINS/BD
    sensors: [bd]
    paper_max_error_m: {north: 275.1, east: -183.4, position: 219.8}
  - name: SINS/BDfix
    sensors: [bdfix]
    paper_max_error_m: {north: 275.1, east: -183.4, position: 219.8}
  - name: SINS/BDfix/DVL
    sensors: [bdfix, dvl]
    paper_max_error_m: {north: -118.6, east: -98.7, position: 109.1}
sweep:
  grid:
    bdfix.noise_m: [10.0, 30.0, 100.0, 300.0, 700.0, 1000.0]
