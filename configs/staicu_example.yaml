# The paper's robot and motion: S. Staicu, "Inverse dynamics of the Agile Wrist spherical
# parallel robot", eq. (1)-(4) and (17). Every robot value below is also the default.
robot:
  radius: 0.074                      # r [m]
  theta_deg: 35.264389682754654      # asin(1/sqrt(3)): motor axes below the base plane
  delta_deg: 30
  beta_deg: 90                       # proximal link angle
  gamma_deg: 90                      # distal link angle
  leg_azimuths_deg: [0, 120, -120]   # alpha_A, alpha_B, alpha_C
  gravity: [0, 0, -9.81]             # [m/s^2], base frame
  proximal: {mass: 0.14}             # com + inertia omitted: thin arc of radius r
  distal: {mass: 0.14}
  platform: {mass: 0.7}              # thin triangular plate
motion:                              # eq. (3): alpha_l = alpha_l* (1 - cos(2 pi t / 3))
  law: cosine
  amplitude_deg: [5, 10, 15]         # alpha* = (pi/36, pi/18, pi/12)
  period: 3.0
  duration: 3.0
  samples: 301
