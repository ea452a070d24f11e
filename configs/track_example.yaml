# Keep the camera on a target that circles the vertical at 60 deg/s, on the paper's robot with
# the reorientation example's limits. A receding-horizon tracker re-plans every 10 ms over
# 20 intervals (0.2 s) from the plant's state, each re-plan at most 3 real-time iterations of
# compiled code; the plan computed from the state at t_k takes over at t_k + 10 ms (latency:
# interval), as on a controller. The plant is the model, run by a 1 kHz PD + feed-forward loop.
# `agile-wrist track configs/track_example.yaml --out results/track_example`
# `agile-wrist codegen configs/track_example.yaml --tracker --out results/track_codegen`
robot: {}                            # the paper's robot
task:
  objective: min_tracking
  duration: 2.0                      # [s]
  target:
    law: constant_rate
    start: {point: [0.3, 0, 1]}      # a direction in the base frame
    axis: [0, 0, 1]
    rate_deg: 60                     # [deg/s] about the axis
limits:
  torque: [0.5, 0.5, 0.5]            # [N m] on the links
  speed: [30, 30, 30]                # [rad/s] link side
  min_conditioning: 0.05
tracking:
  tolerance_deg: 0.01                # on target below this
  horizon: 20                        # intervals of the receding horizon
  interval: 0.01                     # [s] re-planning period (and node spacing: node_spacing)
  max_iterations: 3                  # real-time iterations per re-plan
  preview: full                      # the tracker knows the target's path ahead
  latency: interval                  # the plan takes over one interval after its measurement
  threads: 1                         # BLAS / OpenMP threads of the process while it tracks
