# The paper's section 4 scenario (Gao, Zhang, Wang, Sensors 2014).
name: paper-base
duration_s: 10800.0
seed: 2014
earth:
  g0_mps2: 9.7805            # section 4, item 3
trajectory:
  start_lat_deg: 45.7796     # item 1
  start_lon_deg: 126.6705
  height_m: 0.0              # sea level (MODEL.md)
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
