# How do the proximal arc angle and the camera's mass trade against the minimum
# reorientation time? The reorientation example (turn the camera to look at a point, roll
# free, inside a 35-degree cone, 0.5 N m motors) for three arc angles and three payloads.
# `agile-wrist sweep configs/sweep_example.yaml --out results/sweep_example`
base: reorient_example.yaml
run: optimize
vary:
  robot.beta_deg: [75, 90, 105]
  robot.payload.mass: [0.02, 0.1, 0.2]
plots:
  - {x: robot.beta_deg, y: robot.payload.mass, value: duration}
  - {x: duration, y: peak_torque_max}
