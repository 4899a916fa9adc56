# Table 3 of the paper: SINS/BD/DVL with the traditional EKF against the CKF.
extends: base.yaml
name: table3
monte_carlo: 10             # Monte Carlo runs; the CKF row is table2's SINS/BD/DVL row (run once, copied)
sensors: [bd, dvl]
rows:
  - name: EKF
    filter: {kind: ekf}
  - name: CKF
    filter: {kind: ckf}
