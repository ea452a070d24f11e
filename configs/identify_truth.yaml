# The plant of configs/identify_example.yaml written as a config: the robot as built, which
# identification estimates. `agile-wrist report` on it is the truth the identified model's
# report is held against.
robot:
  radius: 0.09
  theta_deg: 25.0
  delta_deg: 20.0
  beta_deg: 80.0
  gamma_deg: 100.0
  leg_azimuths_deg: [5.0, 118.0, -125.0]
  proximal: {mass: 0.2}
  distal:
    mass: 0.11
    com: [0.02, -0.01, 0.05]
    inertia: [[3.0e-4, 1.0e-5, -2.0e-5], [1.0e-5, 2.5e-4, 3.0e-5], [-2.0e-5, 3.0e-5, 1.0e-4]]
  legs:
    A:
      distal:
        mass: 0.13
        com: [0.025, -0.01, 0.05]
        inertia: [[3.5e-4, 1.0e-5, -2.0e-5], [1.0e-5, 2.5e-4, 3.0e-5], [-2.0e-5, 3.0e-5, 1.2e-4]]
  platform: {mass: 0.5}
  payload:
    mass: 0.45
    com: [0.017, 0.02, 0.04]
    inertia: [[2.0e-4, 0, 1.0e-5], [0, 3.0e-4, 0], [1.0e-5, 0, 1.5e-4]]
limits:
  torque: [0.5, 0.5, 0.5]
motors:
  default: {gear_ratio: 10, rotor_inertia: 2.0e-6, viscous_friction: 2.0e-5, coulomb_friction: 2.0e-3,
            peak_torque: 0.05, rated_torque: 0.02}
