# Table 2 of the paper: SINS/BD, SINS/DVL and SINS/BD/DVL, all with the CKF.
extends: base.yaml
name: table2
monte_carlo: 10             # Monte Carlo runs (run indices 0..9); `--set monte_carlo=N` for more
filter: {kind: ckf}
rows:
  - name: SINS/BD
    sensors: [bd]
  - name: SINS/DVL
    sensors: [dvl]
    # SINS/DVL cannot observe position: started from a position fix (MODEL.md), not 0.5 deg off.
    initial_errors: {lat_deg: 0.0, lon_deg: 0.0}
  - name: SINS/BD/DVL
    sensors: [bd, dvl]
