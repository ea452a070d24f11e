# Can these motors drive the paper's motion? `agile-wrist report configs/staicu_report.yaml
# --out results/staicu_report` (exit code 0: yes, 1: no).
robot:
  radius: 0.074
  proximal: {mass: 0.14}
  distal: {mass: 0.14}
  platform: {mass: 0.7}
motion:                              # eq. (3), the paper's motion
  law: cosine
  amplitude_deg: [5, 10, 15]
  period: 3.0
  samples: 301
limits:
  min_conditioning: 0.05
motors:
  library: motor_library.yaml
  default: {model: bldc-32-g14}      # all three motors ...
  C: {model: bldc-22-g5}             # ... but motor C, a smaller one
