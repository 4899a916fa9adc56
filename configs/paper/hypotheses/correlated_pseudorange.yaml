# Hypothesis: the paper's pseudo-ranges carried slowly varying errors (ionosphere, troposphere,
# multipath residuals) that a white-noise filter cannot average out: a first-order Gauss-Markov
# error per satellite of stationary std pseudorange_gm_sigma_m and 600 s correlation time,
# unmodelled by the filters. 2 rows x 5 points x 3 Monte Carlo runs = 30 runs.
extends: ../table2.yaml
name: hyp-correlated-pseudorange
monte_carlo: 3
log: {mcap: false, rerun: false}   # tables and figures only: no playback logs
beidou: {pseudorange_gm_tau_s: 600.0}
paper: {table: Table 2, note: "Per-satellite Gauss-Markov pseudo-range error (tau 600 s), not modelled by the filters."}
rows:
  - name: SINS/BD
    sensors: [bd]
    paper_max_error_m: {north: 275.1, east: -183.4, position: 219.8}
  - name: SINS/BD/DVL
    sensors: [bd, dvl]
    paper_max_error_m: {north: -118.6, east: -98.7, position: 109.1}
sweep:
  grid:
    beidou.pseudorange_gm_sigma_m: [0.0, 5.0, 10.0, 20.0, 50.0]
