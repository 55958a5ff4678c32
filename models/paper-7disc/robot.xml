<mujoco model="paper-7disc">
  <compiler angle="radian"/>

  <option integrator="implicitfast" solver="PGS">
    <flag contact="disable"/>
  </option>

  <statistic extent="0.57" center="0 0 0.085"/>

  <worldbody>
    <geom name="disc0" size="0.03 0.0015" type="cylinder" contype="0" conaffinity="0" rgba="0.2 0.45 0.8 1"/>
    <geom name="rod0" size="0.0015 0.00770833" pos="0 0 0.00770833" quat="0 1 0 0" type="cylinder" contype="0" conaffinity="0" rgba="0.75 0.75 0.78 1"/>
    <site name="disc0_c1" size="0.00072" pos="0.025 0 0" rgba="0.9 0.5 0.1 1"/>
    <site name="disc0_c2" size="0.00072" pos="-0.0125 0.0216506 0" rgba="0.9 0.5 0.1 1"/>
    <site name="disc0_c3" size="0.00072" pos="-0.0125 -0.0216506 0" rgba="0.9 0.5 0.1 1"/>
    <body name="e1" pos="0 0 0.0154167" gravcomp="1">
      <joint name="e1_axial" type="slide" stiffness="1.10041e+07" damping="22008.1"/>
      <joint name="e1_ball" type="ball" stiffness="8.10119" armature="3.24048e-05" damping="0.0040506"/>
      <geom name="rod1" size="0.0015 0.0154167" pos="0 0 0.0154167" quat="0 1 0 0" type="cylinder" contype="0" conaffinity="0" rgba="0.75 0.75 0.78 1" mass="0.00224268"/>
      <body name="e2" pos="0 0 0.0308333" gravcomp="1">
        <joint name="e2_axial" type="slide" stiffness="1.10041e+07" damping="22008.1"/>
        <joint name="e2_ball" type="ball" stiffness="8.10119" armature="3.24048e-05" damping="0.0040506"/>
        <geom name="rod2" size="0.0015 0.0154167" pos="0 0 0.0154167" quat="0 1 0 0" type="cylinder" contype="0" conaffinity="0" rgba="0.75 0.75 0.78 1" mass="0.00224268"/>
        <body name="disc1" pos="0 0 0.0154167" gravcomp="1">
          <geom name="disc1" size="0.03 0.0015" type="cylinder" contype="0" conaffinity="0" rgba="0.2 0.45 0.8 1" mass="0.005"/>
          <site name="disc1_c1" size="0.00072" pos="0.025 0 0" rgba="0.9 0.5 0.1 1"/>
          <site name="disc1_c2" size="0.00072" pos="-0.0125 0.0216506 0" rgba="0.9 0.5 0.1 1"/>
          <site name="disc1_c3" size="0.00072" pos="-0.0125 -0.0216506 0" rgba="0.9 0.5 0.1 1"/>
        </body>
        <body name="e3" pos="0 0 0.0308333" gravcomp="1">
          <joint name="e3_axial" type="slide" stiffness="1.10041e+07" damping="22008.1"/>
          <joint name="e3_ball" type="ball" stiffness="8.10119" armature="3.24048e-05" damping="0.0040506"/>
          <geom name="rod3" size="0.0015 0.0154167" pos="0 0 0.0154167" quat="0 1 0 0" type="cylinder" contype="0" conaffinity="0" rgba="0.75 0.75 0.78 1" mass="0.00224268"/>
          <body name="e4" pos="0 0 0.0308333" gravcomp="1">
            <joint name="e4_axial" type="slide" stiffness="1.10041e+07" damping="22008.1"/>
            <joint name="e4_ball" type="ball" stiffness="8.10119" armature="3.24048e-05" damping="0.0040506"/>
            <geom name="rod4" size="0.0015 0.0154167" pos="0 0 0.0154167" quat="0 1 0 0" type="cylinder" contype="0" conaffinity="0" rgba="0.75 0.75 0.78 1" mass="0.00224268"/>
            <body name="disc2" pos="0 0 0.0154167" gravcomp="1">
              <geom name="disc2" size="0.03 0.0015" type="cylinder" contype="0" conaffinity="0" rgba="0.2 0.45 0.8 1" mass="0.005"/>
              <site name="disc2_c1" size="0.00072" pos="0.025 0 0" rgba="0.9 0.5 0.1 1"/>
              <site name="disc2_c2" size="0.00072" pos="-0.0125 0.0216506 0" rgba="0.9 0.5 0.1 1"/>
              <site name="disc2_c3" size="0.00072" pos="-0.0125 -0.0216506 0" rgba="0.9 0.5 0.1 1"/>
            </body>
            <body name="e5" pos="0 0 0.0308333" gravcomp="1">
              <joint name="e5_axial" type="slide" stiffness="1.10041e+07" damping="22008.1"/>
              <joint name="e5_ball" type="ball" stiffness="8.10119" armature="3.24048e-05" damping="0.0040506"/>
              <geom name="rod5" size="0.0015 0.0154167" pos="0 0 0.0154167" quat="0 1 0 0" type="cylinder" contype="0" conaffinity="0" rgba="0.75 0.75 0.78 1" mass="0.00224268"/>
              <body name="e6" pos="0 0 0.0308333" gravcomp="1">
                <joint name="e6_axial" type="slide" stiffness="1.10041e+07" damping="22008.1"/>
                <joint name="e6_ball" type="ball" stiffness="8.10119" armature="3.24048e-05" damping="0.0040506"/>
                <geom name="rod6" size="0.0015 0.0154167" pos="0 0 0.0154167" quat="0 1 0 0" type="cylinder" contype="0" conaffinity="0" rgba="0.75 0.75 0.78 1" mass="0.00224268"/>
                <body name="disc3" pos="0 0 0.0154167" gravcomp="1">
                  <geom name="disc3" size="0.03 0.0015" type="cylinder" contype="0" conaffinity="0" rgba="0.2 0.45 0.8 1" mass="0.005"/>
                  <site name="disc3_c1" size="0.00072" pos="0.025 0 0" rgba="0.9 0.5 0.1 1"/>
                  <site name="disc3_c2" size="0.00072" pos="-0.0125 0.0216506 0" rgba="0.9 0.5 0.1 1"/>
                  <site name="disc3_c3" size="0.00072" pos="-0.0125 -0.0216506 0" rgba="0.9 0.5 0.1 1"/>
                </body>
                <body name="e7" pos="0 0 0.0308333" gravcomp="1">
                  <joint name="e7_axial" type="slide" stiffness="1.10041e+07" damping="22008.1"/>
                  <joint name="e7_ball" type="ball" stiffness="8.10119" armature="3.24048e-05" damping="0.0040506"/>
                  <geom name="rod7" size="0.0015 0.0154167" pos="0 0 0.0154167" quat="0 1 0 0" type="cylinder" contype="0" conaffinity="0" rgba="0.75 0.75 0.78 1" mass="0.00224268"/>
                  <body name="e8" pos="0 0 0.0308333" gravcomp="1">
                    <joint name="e8_axial" type="slide" stiffness="1.10041e+07" damping="22008.1"/>
                    <joint name="e8_ball" type="ball" stiffness="8.10119" armature="3.24048e-05" damping="0.0040506"/>
                    <geom name="rod8" size="0.0015 0.0154167" pos="0 0 0.0154167" quat="0 1 0 0" type="cylinder" contype="0" conaffinity="0" rgba="0.75 0.75 0.78 1" mass="0.00224268"/>
                    <body name="disc4" pos="0 0 0.0154167" gravcomp="1">
                      <geom name="disc4" size="0.03 0.0015" type="cylinder" contype="0" conaffinity="0" rgba="0.2 0.45 0.8 1" mass="0.005"/>
                      <site name="disc4_c1" size="0.00072" pos="0.025 0 0" rgba="0.9 0.5 0.1 1"/>
                      <site name="disc4_c2" size="0.00072" pos="-0.0125 0.0216506 0" rgba="0.9 0.5 0.1 1"/>
                      <site name="disc4_c3" size="0.00072" pos="-0.0125 -0.0216506 0" rgba="0.9 0.5 0.1 1"/>
                    </body>
                    <body name="e9" pos="0 0 0.0308333" gravcomp="1">
                      <joint name="e9_axial" type="slide" stiffness="1.10041e+07" damping="22008.1"/>
                      <joint name="e9_ball" type="ball" stiffness="8.10119" armature="3.24048e-05" damping="0.0040506"/>
                      <geom name="rod9" size="0.0015 0.0154167" pos="0 0 0.0154167" quat="0 1 0 0" type="cylinder" contype="0" conaffinity="0" rgba="0.75 0.75 0.78 1" mass="0.00224268"/>
                      <body name="e10" pos="0 0 0.0308333" gravcomp="1">
                        <joint name="e10_axial" type="slide" stiffness="1.10041e+07" damping="22008.1"/>
                        <joint name="e10_ball" type="ball" stiffness="8.10119" armature="3.24048e-05" damping="0.0040506"/>
                        <geom name="rod10" size="0.0015 0.0154167" pos="0 0 0.0154167" quat="0 1 0 0" type="cylinder" contype="0" conaffinity="0" rgba="0.75 0.75 0.78 1" mass="0.00224268"/>
                        <body name="disc5" pos="0 0 0.0154167" gravcomp="1">
                          <geom name="disc5" size="0.03 0.0015" type="cylinder" contype="0" conaffinity="0" rgba="0.2 0.45 0.8 1" mass="0.005"/>
                          <site name="disc5_c1" size="0.00072" pos="0.025 0 0" rgba="0.9 0.5 0.1 1"/>
                          <site name="disc5_c2" size="0.00072" pos="-0.0125 0.0216506 0" rgba="0.9 0.5 0.1 1"/>
                          <site name="disc5_c3" size="0.00072" pos="-0.0125 -0.0216506 0" rgba="0.9 0.5 0.1 1"/>
                        </body>
                        <body name="e11" pos="0 0 0.0308333" gravcomp="1">
                          <joint name="e11_axial" type="slide" stiffness="1.10041e+07" damping="22008.1"/>
                          <joint name="e11_ball" type="ball" stiffness="8.10119" armature="3.24048e-05" damping="0.0040506"/>
                          <geom name="rod11" size="0.0015 0.0154167" pos="0 0 0.0154167" quat="0 1 0 0" type="cylinder" contype="0" conaffinity="0" rgba="0.75 0.75 0.78 1" mass="0.00224268"/>
                          <body name="e12" pos="0 0 0.0308333" gravcomp="1">
                            <joint name="e12_axial" type="slide" stiffness="1.10041e+07" damping="22008.1"/>
                            <joint name="e12_ball" type="ball" stiffness="8.10119" armature="3.24048e-05" damping="0.0040506"/>
                            <geom name="rod12" size="0.0015 0.00770833" pos="0 0 0.00770833" quat="0 1 0 0" type="cylinder" contype="0" conaffinity="0" rgba="0.75 0.75 0.78 1" mass="0.00112134"/>
                            <body name="disc6" pos="0 0 0.0154167" gravcomp="1">
                              <geom name="disc6" size="0.03 0.0015" type="cylinder" contype="0" conaffinity="0" rgba="0.2 0.45 0.8 1" mass="0.005"/>
                              <site name="disc6_c1" size="0.00072" pos="0.025 0 0" rgba="0.9 0.5 0.1 1"/>
                              <site name="disc6_c2" size="0.00072" pos="-0.0125 0.0216506 0" rgba="0.9 0.5 0.1 1"/>
                              <site name="disc6_c3" size="0.00072" pos="-0.0125 -0.0216506 0" rgba="0.9 0.5 0.1 1"/>
                              <site name="tip" size="0.002" rgba="1 0 0 1"/>
                            </body>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <spatial name="cable1" width="0.0006" rgba="0.9 0.5 0.1 1" springlength="0.37">
      <site site="disc0_c1"/>
      <site site="disc1_c1"/>
      <site site="disc2_c1"/>
      <site site="disc3_c1"/>
      <site site="disc4_c1"/>
      <site site="disc5_c1"/>
      <site site="disc6_c1"/>
    </spatial>
    <spatial name="cable2" width="0.0006" rgba="0.9 0.5 0.1 1" springlength="0.37">
      <site site="disc0_c2"/>
      <site site="disc1_c2"/>
      <site site="disc2_c2"/>
      <site site="disc3_c2"/>
      <site site="disc4_c2"/>
      <site site="disc5_c2"/>
      <site site="disc6_c2"/>
    </spatial>
    <spatial name="cable3" width="0.0006" rgba="0.9 0.5 0.1 1" springlength="0.37">
      <site site="disc0_c3"/>
      <site site="disc1_c3"/>
      <site site="disc2_c3"/>
      <site site="disc3_c3"/>
      <site site="disc4_c3"/>
      <site site="disc5_c3"/>
      <site site="disc6_c3"/>
    </spatial>
  </tendon>

  <actuator>
    <general name="cable1" tendon="cable1" ctrlrange="0 50" ctrllimited="true" gear="-1"/>
    <general name="weight1" tendon="cable1" gear="-1" biastype="affine" gainprm="0"/>
    <general name="cable2" tendon="cable2" ctrlrange="0 50" ctrllimited="true" gear="-1"/>
    <general name="weight2" tendon="cable2" gear="-1" biastype="affine" gainprm="0"/>
    <general name="cable3" tendon="cable3" ctrlrange="0 50" ctrllimited="true" gear="-1"/>
    <general name="weight3" tendon="cable3" gear="-1" biastype="affine" gainprm="0"/>
  </actuator>

  <sensor>
    <framepos objtype="site" objname="tip" name="tip_pos"/>
    <framequat objtype="site" objname="tip" name="tip_quat"/>

    <tendonpos tendon="cable1" name="cable1_length"/>

    <tendonvel tendon="cable1" name="cable1_speed"/>

    <tendonpos tendon="cable2" name="cable2_length"/>

    <tendonvel tendon="cable2" name="cable2_speed"/>

    <tendonpos tendon="cable3" name="cable3_length"/>

    <tendonvel tendon="cable3" name="cable3_speed"/>
  </sensor>

  <custom>
    <numeric name="torsion_stiffness" size="1" data="4.65397"/>
  </custom>
</mujoco>
