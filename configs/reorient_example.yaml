# Minimum-time camera reorientation on the paper's wrist, carrying a small camera:
# turn the camera axis to look at a point, roll left free, inside a 35-degree tilt cone.
robot:
  radius: 0.074
  proximal: {mass: 0.14}
  distal: {mass: 0.14}
  platform: {mass: 0.7}
  payload: {mass: 0.05, com: [0, 0, 0.03], inertia: [[2e-5, 0, 0], [0, 2e-5, 0], [0, 0, 1e-5]]}
task:
  objective: min_time
  path: free
  start: {euler_deg: [0, 0, 0]}
  goal: {point: [0.35, -0.25, 1.0]}  # camera axis direction, base frame; roll free
  camera_axis: [0, 0, 1]             # in the platform frame
  tilt_cone_deg: 35
limits:
  torque: [0.5, 0.5, 0.5]            # |m10| [N m]
  speed: [30, 30, 30]                # |w10| [rad/s]
  min_conditioning: 0.05             # singularity margin
solver:
  nodes: 40
