# The paper's sensors along a real vehicle's track (issue 21 item 7, docs/recordings.md "A recorded
# track drives the simulator"): Beidou pseudo-ranges and the DVL with the paper's errors, simulated
# along each of the 13 A-KIT AUV tracks (the post-processed Delph INS of data/real/akit-trajN, from
# make real-akit), the height held at the track's first. The tracks turn and change speed as Table
# 1's straight segments do not. Beidou's satellites are placed for the Mediterranean (the paper's
# C03 is below the mask there): two GEO slots and the paper's two IGSO-like orbits turned 85 deg west.
extends: ../paper/base.yaml
name: akit-track
duration_s: 398.0               # every A-KIT reference spans at least 398 s
seed: 2024
monte_carlo: 3
metrics: {eval_start_s: 60.0}
trajectory: {recording: ../../data/real/akit-traj1}
beidou:
  satellites:
    - {name: C05, geo_lon_deg: 58.75}
    - {name: C02, geo_lon_deg: 80.0}
    - {name: IGSO-1, radius_m: 42164172.0, inclination_deg: 55.0, raan_deg: -27.0, arg_lat_deg: 60.0}
    - {name: IGSO-2, radius_m: 42164172.0, inclination_deg: 55.0, raan_deg: -87.0, arg_lat_deg: 120.0}
rows:
  - {name: EKF, filter: {kind: ekf}}
  - {name: CKF, filter: {kind: ckf}}
sweep:
  grid:
    trajectory.recording:
      - ../../data/real/akit-traj1
      - ../../data/real/akit-traj2
      - ../../data/real/akit-traj3
      - ../../data/real/akit-traj4
      - ../../data/real/akit-traj5
      - ../../data/real/akit-traj6
      - ../../data/real/akit-traj7
      - ../../data/real/akit-traj8
      - ../../data/real/akit-traj9
      - ../../data/real/akit-traj10
      - ../../data/real/akit-traj11
      - ../../data/real/akit-traj12
      - ../../data/real/akit-traj13
