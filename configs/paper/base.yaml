# The paper's section 4 scenario (Gao, Zhang, Wang, Sensors 2014).
name: paper-base
duration_s: 10800.0
seed: 2014
earth:
  g0_mps2: 9.7805            # section 4, item 3
trajectory:
  start_lat_deg: 45.7796     # item 1
  start_lon_deg: 126.6705
  height_m: 0.0              # sea level (docs/model.md)
  pitch:   {amplitude_deg: 5.0, period_s: 8.0,  mean_deg: 0.0}
  roll:    {amplitude_deg: 3.0, period_s: 6.0,  mean_deg: 0.0}
  heading: {amplitude_deg: 8.0, period_s: 10.0, mean_deg: 30.0}
  segments:                  # Table 1, accelerations as East/North components in n
    - {start_s: 0.0,    end_s: 300.0,   accel_east_mps2: 0.0,   accel_north_mps2: 0.0}    # mooring
    - {start_s: 300.0,  end_s: 620.0,   accel_east_mps2: 0.025, accel_north_mps2: 0.035}
    - {start_s: 620.0,  end_s: 1620.0,  accel_east_mps2: 0.0,   accel_north_mps2: 0.0}
    - {start_s: 1620.0, end_s: 2100.0,  accel_east_mps2: -0.04, accel_north_mps2: 0.005}
    - {start_s: 2100.0, end_s: 3100.0,  accel_east_mps2: 0.0,   accel_north_mps2: 0.0}
    - {start_s: 3100.0, end_s: 3700.0,  accel_east_mps2: 0.007, accel_north_mps2: -0.035}
    - {start_s: 3700.0, end_s: 5200.0,  accel_east_mps2: 0.0,   accel_north_mps2: 0.0}
    - {start_s: 5200.0, end_s: 6200.0,  accel_east_mps2: 0.018, accel_north_mps2: 0.015}
    - {start_s: 6200.0, end_s: 10800.0, accel_east_mps2: 0.0,   accel_north_mps2: 0.0}
imu:
  rate_hz: 100.0
  gyro_bias_deg_per_h: [0.01, 0.01, 0.01]      # item 5: gyro constant drift
  arw_deg_per_sqrt_h: [0.005, 0.005, 0.005]    # item 6: "random noise 0.005 deg/h", read as ARW (docs/model.md)
  accel_bias_g0: [1.0e-4, 1.0e-4, 0.0]         # item 7: x and y only in the paper
  vrw_g0_per_sqrt_hz: [1.0e-5, 1.0e-5, 0.0]    # item 8: "random noise 1e-5 g0", read as VRW (docs/model.md)
  gyro_scale_factor_ppm: [0.0, 0.0, 0.0]       # not in the paper
  accel_scale_factor_ppm: [0.0, 0.0, 0.0]
  gyro_bias_instability_deg_per_h: [0.0, 0.0, 0.0]
  gyro_bias_instability_tau_s: 3600.0
  accel_bias_instability_g0: [0.0, 0.0, 0.0]
  accel_bias_instability_tau_s: 3600.0
beidou:
  interval_s: 0.5                # section 4
  phase_s: 0.0
  latency_s: 0.0
  outages_s: []
  elevation_mask_deg: 10.0
  pseudorange_noise_m: 5.0       # not in the paper (docs/model.md)
  pseudorange_rate_noise_mps: 0.05
  pseudorange_gm_sigma_m: 0.0    # correlated pseudo-range error (Gauss-Markov), off in the paper base
  pseudorange_gm_tau_s: 600.0
  ephemeris_error_sigma_m: 0.0   # satellite position error per ECEF axis, off
  light_time: true
  clock:                         # eq. (8) as read by docs/model.md
    bias_m: 30.0                 # item 9
    drift_mps: 0.01              # item 10 (initial drift)
    drift_sigma_mps: 0.01        # stationary std of the drift (our choice)
    drift_tau_s: 1800.0          # item 11
  satellites:                    # not in the paper: 2 BeiDou GEO + 2 IGSO-like (docs/sensors.md)
    - {name: C03, geo_lon_deg: 110.5}
    - {name: C04, geo_lon_deg: 160.0}
    - {name: IGSO-1, radius_m: 42164172.0, inclination_deg: 55.0, raan_deg: 58.0, arg_lat_deg: 60.0}
    - {name: IGSO-2, radius_m: 42164172.0, inclination_deg: 55.0, raan_deg: -2.0, arg_lat_deg: 120.0}
dvl:
  interval_s: 0.1                # section 4
  phase_s: 0.0
  latency_s: 0.0
  outages_s: []
  velocity_drift_sigma_mps: 0.05 # item 12
  velocity_drift_tau_s: 300.0    # item 15
  drift_angle_sigma_arcmin: 1.0  # item 14
  drift_angle_tau_s: 900.0       # item 15
  scale_factor_ppm: 100.0        # item 13: dC = 1e-4
  speed_noise_mps: 0.01          # not in the paper
  drift_angle_noise_deg: 0.0     # not in the paper
  across_track_noise_mps: 0.003  # not in the paper: white, across the measured direction, as R assumes
  min_speed_mps: 1.0e-6          # drift angle defined as 0 below it
  across_track_sigma_floor_mps: 0.003  # least across-track std of the filters' R (docs/sensors.md)
