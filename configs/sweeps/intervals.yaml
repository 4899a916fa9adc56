# Beidou and DVL sampling intervals (the paper: 0.5 s and 0.1 s), SINS/BD/DVL with the CKF.
# Short by default: 3600 s runs, 2 Monte Carlo runs per point: 4 x 3 points x 2 = 24 runs,
# about 2 min on 2 cores. Longer: --set duration_s=10800 --set monte_carlo=10.
extends: ../paper/base.yaml
name: sweep-intervals
duration_s: 3600.0
monte_carlo: 2
sensors: [bd, dvl]
filter: {kind: ckf}
rows:
  - name: SINS/BD/DVL
sweep:
  grid:
    beidou.interval_s: [0.5, 1.0, 2.0, 5.0]
    dvl.interval_s: [0.1, 0.5, 1.0]
