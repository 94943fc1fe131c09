name: arm4
kinematics: arm4
camera_azimuth_deg: 0
min_separation_deg: 6
settle_s: 0.25
exposure_s: 0.1
axes:
  turntable:     {min: -360, max: 360, max_rate_deg_per_min: 3600, accel_deg_per_s2: 90, home: min, controller: main, letter: X, steps_per_deg: 80}
  camera_tilt:   {min: 0, max: 80, max_rate_deg_per_min: 1200, accel_deg_per_s2: 40, home: min, controller: main, letter: Y, steps_per_deg: 80}
  light_azimuth: {min: 0, max: 360, max_rate_deg_per_min: 2400, accel_deg_per_s2: 60, home: min, controller: main, letter: Z, steps_per_deg: 80}
  light_tilt:    {min: 0, max: 85, max_rate_deg_per_min: 1200, accel_deg_per_s2: 40, home: min, controller: main, letter: A, steps_per_deg: 80}
controllers:
  main: {address: /dev/ttyUSB0, baud: 115200, trigger: coolant, trigger_pulse_s: 0.05, homing: true, soft_limits: true, hard_limits: false, homing_pulloff_deg: 1, homing_seek_deg_per_min: 600, homing_feed_deg_per_min: 60}
