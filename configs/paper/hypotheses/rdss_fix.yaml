# Hypothesis (issue 20 item 7): the paper's "Beidou" aiding was an RDSS-like active position
# fix whose errors are slow, not white: 5 m of white noise plus a first-order Gauss-Markov error
# per axis of 50-150 m with a correlation time of 1-10 min, no Doppler (bdfix.gm_sigma_m,
# gm_tau_s; the filters' R holds the variance, not the correlation). 2 rows x 6 points x 3 runs.
extends: ../table2.yaml
name: hyp-rdss-fix
monte_carlo: 3
log: {mcap: false, rerun: false}   # tables and figures only: no playback logs
paper: {table: Table 2, note: "SINS/BDfix: Beidou position fixes (bdfix) with slow (Gauss-Markov) errors."}
bdfix: {noise_m: 5.0}
rows:
  - name: SINS/BDfix
    sensors: [bdfix]
    paper_max_error_m: {north: 275.1, east: -183.4, position: 219.8}
  - name: SINS/BDfix/DVL
    sensors: [bdfix, dvl]
    paper_max_error_m: {north: -118.6, east: -98.7, position: 109.1}
sweep:
  grid:
    bdfix.gm_sigma_m: [50.0, 100.0, 150.0]
    bdfix.gm_tau_s: [60.0, 600.0]
