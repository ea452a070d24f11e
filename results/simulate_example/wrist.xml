<mujoco model="simulate_example">
  <!-- agile-wrist export: the closed chain as a tree (leg A) and two connect
       equalities (legs B, C). Joint angle 0 is the home pose. -->
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.0001" gravity="0.0 0.0 -9.81" integrator="RK4"/>
  <default>
    <geom contype="0" conaffinity="0" density="0"/>
  </default>
  <asset>
    <material name="link" rgba="0.25 0.45 0.8 1"/>
    <material name="platform" rgba="0.85 0.55 0.2 1"/>
    <material name="camera" rgba="0.6 0.2 0.7 1"/>
  </asset>
  <worldbody>
    <light pos="0 0 1" dir="0 0 -1"/>
    <body name="proximal_A" xyaxes="-0.5773502691896258 0.0 -0.8164965809277259 0.0 1.0 0.0">
      <joint name="phi10_A" type="hinge" axis="0 0 1" armature="0.0002352" damping="0.000392" frictionloss="0.0112"/>
      <inertial pos="-0.047109863155201014 0.0 0.04710986315520102" mass="0.14" fullinertia="7.261251108975988e-05 0.00014522502217950532 7.261251108975995e-05 0.0 -6.667839776630603e-05 0.0"/>
      <geom type="capsule" material="link" size="0.00296" fromto="0.0 0.0 0.074 -0.02831857399501664 0.0 0.06836708540583522"/>
      <geom type="capsule" material="link" size="0.00296" fromto="-0.02831857399501664 0.0 0.06836708540583522 -0.05232590180780451 0.0 0.05232590180780452"/>
      <geom type="capsule" material="link" size="0.00296" fromto="-0.05232590180780451 0.0 0.05232590180780452 -0.06836708540583522 0.0 0.028318573995016645"/>
      <geom type="capsule" material="link" size="0.00296" fromto="-0.06836708540583522 0.0 0.028318573995016645 -0.074 0.0 4.531193156845207e-18"/>
      <body name="distal_A" xyaxes="-3.513817913611005e-17 -0.49999999999999994 -0.8660254037844386 3.026513421620155e-17 -0.8660254037844387 0.4999999999999999">
        <joint name="phi21_A" type="hinge" axis="0 0 1"/>
        <inertial pos="0.047109863155201014 0.0 0.04710986315520102" mass="0.14" fullinertia="7.261251108975988e-05 0.00014522502217950532 7.261251108975995e-05 0.0 6.667839776630603e-05 0.0"/>
        <geom type="capsule" material="link" size="0.00296" fromto="0.0 0.0 0.074 0.02831857399501664 0.0 0.06836708540583522"/>
        <geom type="capsule" material="link" size="0.00296" fromto="0.02831857399501664 0.0 0.06836708540583522 0.05232590180780451 0.0 0.05232590180780452"/>
        <geom type="capsule" material="link" size="0.00296" fromto="0.05232590180780451 0.0 0.05232590180780452 0.06836708540583522 0.0 0.028318573995016645"/>
        <geom type="capsule" material="link" size="0.00296" fromto="0.06836708540583522 0.0 0.028318573995016645 0.074 0.0 4.531193156845207e-18"/>
      <body name="platform" xyaxes="-0.7071067811865475 0.4082482904638629 0.5773502691896258 -0.49999999999999994 -0.8660254037844387 0.0">
        <joint name="phi32_A" type="hinge" axis="-0.7071067811865475 -0.49999999999999994 0.5000000000000002"/>
        <inertial pos="-2.8912057932946786e-18 -9.25185853854297e-18 0.03700000000000001" mass="0.7" fullinertia="0.0003593625000000357 0.0003593625000000354 0.0007187249999999993 1.1045888517074324e-19 -1.5111291370393138e-22 -8.683947642996299e-21"/>
        <geom type="capsule" material="platform" size="0.0037" fromto="-0.05232590180780451 -0.03699999999999999 0.03700000000000001 0.058205890843926474 -0.026815560241488796 0.03700000000000001"/>
        <geom type="capsule" material="platform" size="0.0037" fromto="0.058205890843926474 -0.026815560241488796 0.03700000000000001 -0.005879989036121986 0.06381556024148878 0.03700000000000001"/>
        <geom type="capsule" material="platform" size="0.0037" fromto="-0.005879989036121986 0.06381556024148878 0.03700000000000001 -0.05232590180780451 -0.03699999999999999 0.03700000000000001"/>
        <geom type="capsule" material="camera" size="0.0022199999999999998" fromto="0 0 0 0.0 0.0 0.10359999999999998"/>
        <body name="payload">
          <inertial pos="0.0 0.0 0.03" mass="0.05" fullinertia="2e-05 2e-05 1e-05 0.0 0.0 0.0"/>
        </body>
      </body>
      </body>
    </body>
    <body name="proximal_B" xyaxes="0.2886751345948128 -0.5000000000000001 -0.8164965809277259 -0.8660254037844387 -0.4999999999999998 0.0">
      <joint name="phi10_B" type="hinge" axis="0 0 1" armature="0.0002352" damping="0.000392" frictionloss="0.0112"/>
      <inertial pos="-0.047109863155201014 0.0 0.04710986315520102" mass="0.14" fullinertia="7.261251108975988e-05 0.00014522502217950532 7.261251108975995e-05 0.0 -6.667839776630603e-05 0.0"/>
      <geom type="capsule" material="link" size="0.00296" fromto="0.0 0.0 0.074 -0.02831857399501664 0.0 0.06836708540583522"/>
      <geom type="capsule" material="link" size="0.00296" fromto="-0.02831857399501664 0.0 0.06836708540583522 -0.05232590180780451 0.0 0.05232590180780452"/>
      <geom type="capsule" material="link" size="0.00296" fromto="-0.05232590180780451 0.0 0.05232590180780452 -0.06836708540583522 0.0 0.028318573995016645"/>
      <geom type="capsule" material="link" size="0.00296" fromto="-0.06836708540583522 0.0 0.028318573995016645 -0.074 0.0 4.531193156845207e-18"/>
      <body name="distal_B" xyaxes="-3.513817913611005e-17 -0.4999999999999999 -0.8660254037844386 8.577628544745937e-17 -0.8660254037844386 0.4999999999999998">
        <joint name="phi21_B" type="hinge" axis="0 0 1"/>
        <inertial pos="0.047109863155201014 0.0 0.04710986315520102" mass="0.14" fullinertia="7.261251108975988e-05 0.00014522502217950532 7.261251108975995e-05 0.0 6.667839776630603e-05 0.0"/>
        <geom type="capsule" material="link" size="0.00296" fromto="0.0 0.0 0.074 0.02831857399501664 0.0 0.06836708540583522"/>
        <geom type="capsule" material="link" size="0.00296" fromto="0.02831857399501664 0.0 0.06836708540583522 0.05232590180780451 0.0 0.05232590180780452"/>
        <geom type="capsule" material="link" size="0.00296" fromto="0.05232590180780451 0.0 0.05232590180780452 0.06836708540583522 0.0 0.028318573995016645"/>
        <geom type="capsule" material="link" size="0.00296" fromto="0.06836708540583522 0.0 0.028318573995016645 0.074 0.0 4.531193156845207e-18"/>
      </body>
    </body>
    <body name="proximal_C" xyaxes="0.2886751345948128 0.5000000000000001 -0.8164965809277259 0.8660254037844387 -0.4999999999999998 0.0">
      <joint name="phi10_C" type="hinge" axis="0 0 1" armature="0.0002352" damping="0.000392" frictionloss="0.0112"/>
      <inertial pos="-0.047109863155201014 0.0 0.04710986315520102" mass="0.14" fullinertia="7.261251108975988e-05 0.00014522502217950532 7.261251108975995e-05 0.0 -6.667839776630603e-05 0.0"/>
      <geom type="capsule" material="link" size="0.00296" fromto="0.0 0.0 0.074 -0.02831857399501664 0.0 0.06836708540583522"/>
      <geom type="capsule" material="link" size="0.00296" fromto="-0.02831857399501664 0.0 0.06836708540583522 -0.05232590180780451 0.0 0.05232590180780452"/>
      <geom type="capsule" material="link" size="0.00296" fromto="-0.05232590180780451 0.0 0.05232590180780452 -0.06836708540583522 0.0 0.028318573995016645"/>
      <geom type="capsule" material="link" size="0.00296" fromto="-0.06836708540583522 0.0 0.028318573995016645 -0.074 0.0 4.531193156845207e-18"/>
      <body name="distal_C" xyaxes="-3.513817913611005e-17 -0.49999999999999983 -0.8660254037844385 8.577628544745937e-17 -0.8660254037844386 0.49999999999999983">
        <joint name="phi21_C" type="hinge" axis="0 0 1"/>
        <inertial pos="0.047109863155201014 0.0 0.04710986315520102" mass="0.14" fullinertia="7.261251108975988e-05 0.00014522502217950532 7.261251108975995e-05 0.0 6.667839776630603e-05 0.0"/>
        <geom type="capsule" material="link" size="0.00296" fromto="0.0 0.0 0.074 0.02831857399501664 0.0 0.06836708540583522"/>
        <geom type="capsule" material="link" size="0.00296" fromto="0.02831857399501664 0.0 0.06836708540583522 0.05232590180780451 0.0 0.05232590180780452"/>
        <geom type="capsule" material="link" size="0.00296" fromto="0.05232590180780451 0.0 0.05232590180780452 0.06836708540583522 0.0 0.028318573995016645"/>
        <geom type="capsule" material="link" size="0.00296" fromto="0.06836708540583522 0.0 0.028318573995016645 0.074 0.0 4.531193156845207e-18"/>
      </body>
    </body>
  </worldbody>
  <equality>
    <connect name="close_B" body1="distal_B" body2="platform" anchor="0.074 0.0 4.531193156845207e-18" solref="0.0002 1.0" solimp="0.9999 0.9999 0.001 0.5 2.0"/>
    <connect name="close_C" body1="distal_C" body2="platform" anchor="0.074 0.0 4.531193156845207e-18" solref="0.0002 1.0" solimp="0.9999 0.9999 0.001 0.5 2.0"/>
  </equality>
  <actuator>
    <motor name="motor_A" joint="phi10_A" gear="1" ctrllimited="false"/>
    <motor name="motor_B" joint="phi10_B" gear="1" ctrllimited="false"/>
    <motor name="motor_C" joint="phi10_C" gear="1" ctrllimited="false"/>
  </actuator>
</mujoco>
