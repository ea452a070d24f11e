# A small library of motors for `agile-wrist report` (ratings at the motor shaft).
# Values are illustrative of small brushless servo motors with a planetary gearhead.
bldc-32-g14:
  gear_ratio: 14            # motor turns per proximal-link turn
  rotor_inertia: 1.2e-6     # [kg m^2]
  viscous_friction: 2.0e-6  # [N m s/rad], motor side
  coulomb_friction: 8.0e-4  # [N m], motor side
  peak_torque: 0.09         # [N m]
  rated_torque: 0.03        # continuous (RMS) [N m]
  max_speed: 900            # [rad/s]
  stall_torque: 0.12        # linear torque-speed envelope [N m]
  no_load_speed: 1100       # [rad/s]
bldc-22-g5:
  gear_ratio: 5
  rotor_inertia: 4.0e-7
  viscous_friction: 1.0e-6
  coulomb_friction: 5.0e-4
  peak_torque: 0.03
  rated_torque: 0.012
  max_speed: 1200
