# Beidou latency: each pseudo-range arrives latency_s after it is taken (the paper: none).
# Short by default: 3600 s runs, 3 Monte Carlo runs: 5 points x 3 = 15 runs, about 1 min on
# 2 cores. Longer: --set duration_s=10800 --set monte_carlo=10.
extends: ../paper/base.yaml
name: sweep-latency
duration_s: 3600.0
monte_carlo: 3
sensors: [bd, dvl]
filter: {kind: ckf}
rows:
  - name: SINS/BD/DVL
sweep:
  grid:
    beidou.latency_s: [0.0, 0.1, 0.2, 0.5, 1.0]
