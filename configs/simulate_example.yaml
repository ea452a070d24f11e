# Does the camera follow the paper's motion on the wrist as built? The camera is 60 % heavier
# than the model says (0.08 kg, not 0.05), the geared motors of the motor library have rotor
# inertia and friction, the encoders give 4096 counts per motor turn, and a 1 kHz controller
# adds PD (20 Hz bandwidth) to the feed-forward of the nominal model.
# `agile-wrist simulate configs/simulate_example.yaml --out results/simulate_example`
robot:
  radius: 0.074
  proximal: {mass: 0.14}
  distal: {mass: 0.14}
  platform: {mass: 0.7}
  payload: {mass: 0.05, com: [0, 0, 0.03], inertia: [[2e-5, 0, 0], [0, 2e-5, 0], [0, 0, 1e-5]]}
motion:                              # eq. (3), the paper's motion
  law: cosine
  amplitude_deg: [5, 10, 15]
  period: 3.0
limits:
  min_conditioning: 0.05
motors:
  library: motor_library.yaml
  default: {model: bldc-32-g14}
simulate:
  control_rate: 1000                 # [Hz]
  step: 1.0e-4                       # [s]
  settle: 0.2                        # [s] holding the last pose
  controller:
    feedforward: true                # the nominal model's torques along the reference
    bandwidth_hz: 20                 # PD gains, critically damped on the motor-side inertia
    derivative_cutoff_hz: 100
  plant:                             # the robot as built, where it differs from the model
    robot: {payload: {mass: 0.08}}
    motors: {default: {coulomb_friction: 1.2e-3}}   # more friction than the datasheet's
  encoder_counts: 4096               # per motor-shaft turn
  max_pointing_error_deg: 0.1
