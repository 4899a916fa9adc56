# A fusion tick coarser than the GCD of the sensor intervals: the "conventional" subdivision
# the paper argues against (section 3.2). 0.05 s is the GCD tick of the paper; a coarser tick
# processes each sensor's latest sample at the next tick (late, and some never).
# Short by default: 3600 s runs, 3 Monte Carlo runs: 5 points x 3 = 15 runs, about 2 min on
# 2 cores (each tick is a compile of its own). Longer: --set duration_s=10800 --set monte_carlo=10.
extends: ../paper/base.yaml
name: sweep-tick
duration_s: 3600.0
monte_carlo: 3
sensors: [bd, dvl]
filter: {kind: ckf}
rows:
  - name: SINS/BD/DVL
sweep:
  grid:
    fusion.tick_s: [0.05, 0.1, 0.2, 0.5, 1.0]
