# A recorded car drive (issue 21 items 5-6, docs/real-data.md): the HGuide n380 log of the
# onavdata package, 2021-04-27C car hill drive, imported by `make real` into data/real/n380-car
# (not in the repository: the package states no licence). SINS/GNSS-fix with the EKF and the CKF,
# scored against the n380's own INS/GNSS solution (not independent: it fuses the same fixes).
# n380_car_outages.yaml adds GNSS outages.
name: n380-car
recording: ../../data/real/n380-car
duration_s: 510.0             # the reference's span from its first epoch with heading sigma <= 0.2 deg
seed: 2021
monte_carlo_draws: [initial_errors]
monte_carlo: 10
sensors: [bdfix]
imu:                           # the filters' process noise: measured at rest, engine on (docs/real-data.md)
  arw_deg_per_sqrt_h: [0.3, 2.0, 0.15]
  vrw_g0_per_sqrt_hz: [1.0e-3, 5.0e-4, 2.4e-3]
initial_errors:                # 1-sigma, drawn per run: the SINS starts from the reference plus these
  lat_deg: 2.0e-5              # 2.2 m
  lon_deg: 2.0e-5
  vE_mps: 0.1
  vN_mps: 0.1
  phi_x_deg: 0.1
  phi_y_deg: 0.1
  phi_z_deg: 0.5
filter:
  initial_sigma:
    position_floor_m: 2.0
    velocity_floor_mps: 0.1
    attitude_floor_deg: 0.1
    gyro_drift_deg_per_h: 100.0  # measured at rest: mean rates of 40-120 deg/h beyond the Earth's rate (x the largest)
    accel_bias_g0: 2.0e-3
fusion:
  sins_interval_s: 0.01        # the fix waits at most 0.01 s for its tick (the fixes are not on a 0.01 s grid)
metrics:
  eval_start_s: 0.0
  divergence_nees_from_s: 0.0
rows:
  - {name: EKF, filter: {kind: ekf}}
  - {name: CKF, filter: {kind: ckf}}
