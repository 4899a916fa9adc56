# Fusion rules (navbench.fusion.loop): paper (the printed information sum; it collapses within
# minutes, a finding), paper_exact (the same cases, the shared prior counted once; the
# default), federated, centralized. SINS/BD/DVL with the CKF.
# Short by default: 3600 s runs, 3 Monte Carlo runs: 4 points x 3 = 12 runs, about 1-2 min on
# 2 cores. Longer: --set duration_s=10800 --set monte_carlo=10.
extends: ../paper/base.yaml
name: sweep-fusion-rule
duration_s: 3600.0
monte_carlo: 3
sensors: [bd, dvl]
filter: {kind: ckf}
rows:
  - name: SINS/BD/DVL
sweep:
  grid:
    fusion.rule: [paper, paper_exact, federated, centralized]
