# Hypothesis: the paper applied late Beidou pseudo-ranges at their arrival, uncompensated
# (fusion.latency: ignore). A sample taken latency_s before it is applied puts the position
# about speed x latency behind (the ship makes 10 to 18 m/s after 300 s). The paper's 10,800 s scenario,
# 3 Monte Carlo runs with biases and initial errors drawn: 2 rows x 6 points x 3 = 36 runs.
extends: ../table2.yaml
name: hyp-latency
monte_carlo: 3
log: {mcap: false, rerun: false}   # tables and figures only: no playback logs
fusion: {latency: ignore}
paper: {table: Table 2, note: "Beidou latency applied at arrival (fusion.latency: ignore)."}
rows:
  - name: SINS/BD
    sensors: [bd]
    paper_max_error_m: {north: 275.1, east: -183.4, position: 219.8}
  - name: SINS/BD/DVL
    sensors: [bd, dvl]
    paper_max_error_m: {north: -118.6, east: -98.7, position: 109.1}
sweep:
  grid:
    beidou.latency_s: [0.0, 1.0, 2.0, 5.0, 10.0, 15.0]
