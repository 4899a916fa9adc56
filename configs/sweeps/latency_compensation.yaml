# Beidou latency compensated (fusion.latency: compensate, re-filtering from the sample time)
# against ignored (applied at arrival as if taken then): 1,800 s runs scored from 900 s,
# 2 Monte Carlo runs: 2 rows x 4 points x 2 = 16 runs (docs/model.md, Latency compensation).
extends: ../paper/base.yaml
name: sweep-latency-compensation
duration_s: 1800.0
monte_carlo: 2
sensors: [bd, dvl]
filter: {kind: ckf}
rows:
  - name: compensate
    fusion: {latency: compensate}
  - name: ignore
    fusion: {latency: ignore}
sweep:
  grid:
    beidou.latency_s: [0.0, 1.0, 2.0, 5.0]
