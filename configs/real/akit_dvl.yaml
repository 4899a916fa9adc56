# The A-KIT AUV logs (issue 21 items 5-6, docs/real-data.md): SINS/DVL on the sea, the paper's own
# sensor pair, with the EKF and the CKF, scored against the post-processed Delph INS (the GT: it
# used the same IMU and DVL, so it is not independent). `make real-akit` imports the 13
# trajectories of github.com/ansfl/A-KIT (no licence: never committed) into data/real/akit-trajN;
# the sweep runs each (errors as shares of the distance: python -m bench.akit_errors). SINS/DVL
# cannot observe position: the SINS starts from the reference's position; its attitude and
# velocity start off by the drawn initial errors.
extends: ../paper/base.yaml
name: akit-dvl
recording: ../../data/real/akit-traj1
duration_s: 398.0               # every trajectory's reference spans at least 398 s after the time origin
seed: 2024
monte_carlo: 3
monte_carlo_draws: [initial_errors]
sensors: [dvl]
imu:                            # the filters' process noise, measured: the sample-to-sample noise of the
  arw_deg_per_sqrt_h: [0.27, 0.22, 0.105]       # 100 Hz Phins data (vibration and its 1e-4 rad/s, 1e-4 m/s^2
  vrw_g0_per_sqrt_hz: [2.1e-4, 2.9e-4, 2.6e-4]  # quantisation), medians over the 13 trajectories
dvl:                            # measured against the GT after the import's corrections (docs/real-data.md)
  speed_noise_mps: 0.01         # speed error about its mean: 0.006-0.014 m/s rms
  drift_angle_noise_deg: 0.3    # drift-angle error about its mean: 0.16-0.72 deg rms (turns the most)
  across_track_noise_mps: 0.0   # the drift-angle noise above is the measured across-track error
  velocity_drift_sigma_mps: 0.01  # mean speed error -0.008..+0.016 m/s
  drift_angle_sigma_arcmin: 15.0  # mean drift-angle error 0.07-0.33 deg (0.49 on trajectory 9)
initial_errors:                 # 1-sigma, drawn per run (assumption: a Phins-class post-processed GT)
  lat_deg: 0.0                  # from the reference's position: SINS/DVL cannot observe it
  lon_deg: 0.0
  vE_mps: 0.02
  vN_mps: 0.02
  phi_x_deg: 0.01
  phi_y_deg: 0.01
  phi_z_deg: 0.05
filter:
  initial_sigma:
    position_floor_m: 0.5
    velocity_floor_mps: 0.02
    attitude_floor_deg: 0.01
    gyro_drift_deg_per_h: 0.05  # assumption: navigation grade (not measurable here: 1 Hz GT, 400 s)
    accel_bias_g0: 1.0e-3       # measured: the x accelerometer against the GT's gravity and motion, 0.1-2.1 mg
    dvl_velocity_drift_mps: 0.01
    dvl_drift_angle_arcmin: 15.0
    dvl_scale_factor_ppm: 5000.0  # measured: the DVL's speed against the GT's, -0.4 % to +0.8 %
log: {mcap: false, rerun: false}  # no playback logs: `navbench run --set log.mcap=true` for them
fusion:
  sins_interval_s: 0.01         # the DVL's measured lag puts its samples on a 0.01 s grid, not on whole seconds
metrics:
  eval_start_s: 0.0
  divergence_nees_from_s: 0.0
rows:
  - {name: EKF, filter: {kind: ekf}}
  - {name: CKF, filter: {kind: ckf}}
sweep:
  grid:
    recording:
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
