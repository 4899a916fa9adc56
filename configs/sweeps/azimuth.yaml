# Initial azimuth error from 1 to 60 deg, EKF against CKF (docs/model.md: the CKF's edge should
# grow with the nonlinearity; the paper's 5 deg is only mildly nonlinear).
# Short by default so that it runs in minutes: 3600 s runs (scored from 900 s), 3 Monte Carlo
# runs per point: 2 rows x 7 points x 3 = 42 runs, about 3 min on 2 cores.
# The paper's 10,800 s: --set duration_s=10800 --set monte_carlo=10.
extends: ../paper/base.yaml
name: sweep-azimuth
duration_s: 3600.0
monte_carlo: 3
sensors: [bd, dvl]
rows:
  - name: EKF
    filter: {kind: ekf}
  - name: CKF
    filter: {kind: ckf}
sweep:
  grid:
    initial_errors.phi_z_deg: [1.0, 5.0, 10.0, 20.0, 30.0, 45.0, 60.0]
