# The whole loop on a simulated robot: the config below is what the designer believes (the
# prior); simulate.plant is the robot as built (a payload 50 % heavier with its centre of
# mass 7 mm off, another distal link A, twice the motor friction; configs/identify_truth.yaml
# is that plant as a config), logged with drive noise of 1 mN m and a 16384-count encoder.
#   agile-wrist optimize configs/identify_example.yaml --out results/identify_example/excitation
#   agile-wrist simulate configs/identify_example.yaml --trajectory results/identify_example/excitation/trajectory.csv --out results/identify_example/log
#   agile-wrist identify configs/identify_example.yaml --log results/identify_example/log/simulation.csv --validate results/identify_example/held_out/simulation.csv --out results/identify_example/identified
# (scripts/regenerate_results.py runs every step: the log follows the excitation optimize
# designs from the task below, within the motors' shaft ratings; the held-out log follows a
# hand-made Fourier motion, configs/excitation_held_out.csv from scripts/excitation_motion.py;
# the report runs on identified.yaml and on the plant's truth)
task:  # what optimize designs: the motion the log is taken along (identify ignores it)
  objective: excitation
  period: 5.0
  harmonics: 3
  margin: 0.2  # the plant needs about 12 % more torque than the config: a fifth left free
solver: {nodes: 24, refinements: 6}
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
  platform: {mass: 0.5}
  payload:
    mass: 0.3
    com: [0.01, 0.02, 0.04]
    inertia: [[2.0e-4, 0, 1.0e-5], [0, 3.0e-4, 0], [1.0e-5, 0, 1.5e-4]]
limits:
  torque: [0.5, 0.5, 0.5]
motors:
  default: {gear_ratio: 10, rotor_inertia: 2.0e-6, viscous_friction: 1.0e-5, coulomb_friction: 1.0e-3,
            peak_torque: 0.05, rated_torque: 0.02}
simulate:
  settle: 0.0
  controller: {bandwidth_hz: 10}
  encoder_counts: 16384
  noise: {drive: 1.0e-3, seed: 1}
  plant:
    robot:
      payload: {mass: 0.45, com: [0.017, 0.02, 0.04]}
      legs:
        A:
          distal:
            mass: 0.13
            com: [0.025, -0.01, 0.05]
            inertia: [[3.5e-4, 1.0e-5, -2.0e-5], [1.0e-5, 2.5e-4, 3.0e-5], [-2.0e-5, 3.0e-5, 1.2e-4]]
    motors:
      default: {viscous_friction: 2.0e-5, coulomb_friction: 2.0e-3}
