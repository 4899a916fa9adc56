# Hypothesis: Beidou is not always there. One outage of outage length starting at 5,000 s
# (after the last turn): SINS/BD coasts on the free INS, SINS/BD/DVL on the DVL. Where the DVL
# earns its place. 2 rows x 4 points x 3 Monte Carlo runs = 24 runs.
extends: ../table2.yaml
name: hyp-outages
monte_carlo: 3
log: {mcap: false, rerun: false}   # tables and figures only: no playback logs
paper: {table: Table 2, note: "One Beidou outage from 5,000 s of the length in beidou.outages_s."}
rows:
  - name: SINS/BD
    sensors: [bd]
    paper_max_error_m: {north: 275.1, east: -183.4, position: 219.8}
  - name: SINS/BD/DVL
    sensors: [bd, dvl]
    paper_max_error_m: {north: -118.6, east: -98.7, position: 109.1}
sweep:
  grid:
    beidou.outages_s:
      - []
      - [[5000.0, 5600.0]]
      - [[5000.0, 6800.0]]
      - [[5000.0, 8600.0]]
