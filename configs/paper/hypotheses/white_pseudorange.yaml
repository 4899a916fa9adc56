# Hypothesis (a) reworded (issue 20 item 7): what the 1 km white position fix identifies is
# Beidou aiding with about 1 km of white position-domain noise and no useful Doppler, whatever
# its form: pseudo-ranges of 950 m white noise with a good (0.05 m/s) and a useless (5 m/s)
# range rate. 2 rows x 2 points x 3 runs.
extends: ../table2.yaml
name: hyp-white-pseudorange
monte_carlo: 3
log: {mcap: false, rerun: false}
paper: {table: Table 2, note: "Pseudo-ranges with 950 m of white noise."}
beidou: {pseudorange_noise_m: 950.0}
rows:
  - name: SINS/BD
    sensors: [bd]
    paper_max_error_m: {north: 275.1, east: -183.4, position: 219.8}
  - name: SINS/BD/DVL
    sensors: [bd, dvl]
    paper_max_error_m: {north: -118.6, east: -98.7, position: 109.1}
sweep:
  grid:
    beidou.pseudorange_rate_noise_mps: [0.05, 5.0]
