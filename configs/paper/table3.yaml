# Table 3 of the paper: SINS/BD/DVL with the traditional EKF against the CKF.
extends: base.yaml
name: table3
sensors: [bd, dvl]
rows:
  - name: EKF
    filter: {kind: ekf}
  - name: CKF
    filter: {kind: ckf}
