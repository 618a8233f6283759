<mujoco model="skaterl_skate_legs">
  <compiler angle="radian"/>

  <option timestep="0.004" integrator="implicitfast" cone="elliptic" iterations="6" ls_iterations="8">
    <flag autoreset="disable"/>
  </option>

  <size nkey="1"/>

  <visual>
    <global offwidth="1280" offheight="960"/>
    <headlight ambient="0.35 0.35 0.35"/>
  </visual>

  <worldbody>
    <geom name="floor" size="0 0 0.05" type="plane" conaffinity="0"/>
    <camera name="side" quat="0.77188 0.631403 0.0470918 0.0575689" pos="0.6 -3.4 1.25"/>
    <light pos="0 0 4" specular="0.2 0.2 0.2" type="directional"/>
    <light castshadow="false" pos="2 -2 3" dir="-0.485071 0.485071 -0.727607" diffuse="0.3 0.3 0.3"/>
    <body name="base_link">
      <inertial pos="-0.029021 -0.0018945 0.018427" quat="0.507505 0.535485 -0.467283 0.487176" mass="14.89" diaginertia="0.0386209 0.0259886 0.0229845"/>
      <joint name="floating_base" type="free"/>
      <geom name="pelvis" size="0.07 0.105" pos="-0.022 0 0.01" quat="0.707107 0.707107 0 0" type="capsule" contype="0" group="3" rgba="0.8 0.3 0.3 0.4" density="0"/>
      <site name="imu" size="0.01" group="4"/>
      <camera name="track" quat="0.723134 0.688125 0.0411399 0.0432329" pos="0.4 -3.2 0.35" mode="trackcom"/>
      <body name="leg_left_1_link" pos="0 0.075 -0.14353">
        <inertial pos="-0.02571 0 0.02557" quat="0.683483 -0.180447 -0.180052 0.684011" mass="1.02901" diaginertia="0.00185286 0.00154865 0.00061554"/>
        <joint name="leg_left_1_joint" range="-0.785398 0.523599" armature="0.5" damping="2" frictionloss="2" limited="true"/>
        <body name="leg_left_2_link" quat="0.707107 0 0.707107 0">
          <inertial pos="0.00057 0.00881 -0.01125" quat="0.62245 0.663012 -0.300596 0.287425" mass="0.69621" diaginertia="0.000849185 0.000836049 0.000396329"/>
          <joint name="leg_left_2_joint" range="-0.261799 0.523599" armature="0.5" damping="2" frictionloss="2" limited="true"/>
          <body name="leg_left_3_link" quat="0.707107 -0.707107 0 0">
            <inertial pos="0.1521 -0.0094 0.0152" quat="0.477407 0.513091 0.537598 0.468837" mass="4.82" diaginertia="0.028508 0.0265593 0.00483643"/>
            <joint name="leg_left_3_joint" range="-1.74533 0.785398" armature="0.5" damping="2" frictionloss="2" limited="true"/>
            <geom name="left_thigh" size="0.06 0.07" pos="0.15 0 0.015" quat="0.707107 0 -0.707107 0" type="capsule" contype="0" group="3" rgba="0.8 0.3 0.3 0.4" density="0"/>
            <body name="leg_left_4_link" pos="0.3 0 0">
              <inertial pos="0.1368 0.0099 0.0173" quat="0.534197 0.468364 0.489052 0.50606" mass="3.35" diaginertia="0.0247116 0.0228521 0.00347608"/>
              <joint name="leg_left_4_joint" range="0 2.61799" armature="0.5" damping="2" frictionloss="2" limited="true"/>
              <geom name="left_shank" size="0.06 0.07" pos="0.15 0 0.015" quat="0.707107 0 -0.707107 0" type="capsule" contype="0" group="3" rgba="0.8 0.3 0.3 0.4" density="0"/>
              <body name="leg_left_5_link" pos="0.3 0 0">
                <inertial pos="-0.00028 0.01119 0.00859" quat="0.756273 0.0261499 -0.0192013 0.653452" mass="0.68213" diaginertia="0.000822664 0.000820312 0.000374255"/>
                <joint name="leg_left_5_joint" range="-1.309 0.785398" armature="0.5" damping="2" frictionloss="2" limited="true"/>
                <body name="leg_left_6_link" quat="0.707107 0.707107 0 0">
                  <inertial pos="0.06111 0.00336 -0.00497" quat="0.538038 -0.295678 -0.222176 0.757448" mass="2.00843" diaginertia="0.00540622 0.00464528 0.00247062"/>
                  <joint name="leg_left_6_joint" range="-0.523599 0.261799" armature="0.5" damping="2" frictionloss="2" limited="true"/>
                  <geom name="left_foot" size="0.015 0.07 0.105" pos="0.102 0.01 0.0195" type="box" contype="2" group="3" friction="0.8" rgba="0.8 0.3 0.3 0.4" density="0"/>
                  <site name="left_sole" size="0.01" pos="0.117 0 0" quat="0.707107 0 -0.707107 0" group="4"/>
                  <site name="left_foot_touch" size="0.025 0.075 0.11" pos="0.107 0.01 0.0195" type="box" group="4" rgba="0.2 0.8 0.2 0.3"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="leg_right_1_link" pos="0 -0.075 -0.14353">
        <inertial pos="-0.02571 0 0.02557" quat="0.684011 -0.180052 -0.180447 0.683483" mass="1.02901" diaginertia="0.00185286 0.00154865 0.00061554"/>
        <joint name="leg_right_1_joint" range="-0.523599 0.785398" armature="0.5" damping="2" frictionloss="2" limited="true"/>
        <body name="leg_right_2_link" quat="0.707107 0 0.707107 0">
          <inertial pos="0.00057 -0.00881 -0.01125" quat="0.663012 0.62245 -0.287425 0.300596" mass="0.69621" diaginertia="0.000849185 0.000836049 0.000396329"/>
          <joint name="leg_right_2_joint" range="-0.523599 0.261799" armature="0.5" damping="2" frictionloss="2" limited="true"/>
          <body name="leg_right_3_link" quat="0.707107 -0.707107 0 0">
            <inertial pos="0.1521 -0.0094 -0.0152" quat="0.513091 0.477407 0.468837 0.537598" mass="4.82" diaginertia="0.028508 0.0265593 0.00483643"/>
            <joint name="leg_right_3_joint" range="-1.74533 0.785398" armature="0.5" damping="2" frictionloss="2" limited="true"/>
            <geom name="right_thigh" size="0.06 0.07" pos="0.15 0 -0.015" quat="0.707107 0 -0.707107 0" type="capsule" contype="0" group="3" rgba="0.8 0.3 0.3 0.4" density="0"/>
            <body name="leg_right_4_link" pos="0.3 0 0">
              <inertial pos="0.1368 0.0099 -0.0173" quat="0.468364 0.534197 0.50606 0.489052" mass="3.35" diaginertia="0.0247116 0.0228521 0.00347608"/>
              <joint name="leg_right_4_joint" range="0 2.61799" armature="0.5" damping="2" frictionloss="2" limited="true"/>
              <geom name="right_shank" size="0.06 0.07" pos="0.15 0 -0.015" quat="0.707107 0 -0.707107 0" type="capsule" contype="0" group="3" rgba="0.8 0.3 0.3 0.4" density="0"/>
              <body name="leg_right_5_link" pos="0.3 0 0">
                <inertial pos="-0.00028 0.01119 -0.00859" quat="0.756273 -0.0261499 0.0192013 0.653452" mass="0.68213" diaginertia="0.000822664 0.000820312 0.000374255"/>
                <joint name="leg_right_5_joint" range="-1.309 0.785398" armature="0.5" damping="2" frictionloss="2" limited="true"/>
                <body name="leg_right_6_link" quat="0.707107 0.707107 0 0">
                  <inertial pos="0.06111 -0.00336 -0.00497" quat="0.757448 -0.222176 -0.295678 0.538038" mass="2.00843" diaginertia="0.00540622 0.00464528 0.00247062"/>
                  <joint name="leg_right_6_joint" range="-0.261799 0.523599" armature="0.5" damping="2" frictionloss="2" limited="true"/>
                  <geom name="right_foot" size="0.015 0.07 0.105" pos="0.102 -0.01 0.0195" type="box" contype="2" group="3" friction="0.8" rgba="0.8 0.3 0.3 0.4" density="0"/>
                  <site name="right_sole" size="0.01" pos="0.117 0 0" quat="0.707107 0 -0.707107 0" group="4"/>
                  <site name="right_foot_touch" size="0.025 0.075 0.11" pos="0.107 -0.01 0.0195" type="box" group="4" rgba="0.2 0.8 0.2 0.3"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="torso_1_link" pos="0 0 0.14353">
        <inertial pos="-0.00011 -2e-05 -0.00669" quat="-0.00053298 0.707875 0.000527495 0.706337" mass="1.58341" diaginertia="0.000905881 0.00082439 0.000716059"/>
        <body name="torso_2_link" quat="0.707107 -0.707107 0 0">
          <inertial pos="-0.0183 -0.1498 0.0016" quat="0.996281 0.0104346 0.00582621 0.0853265" mass="14.62" diaginertia="0.0257413 0.0239454 0.0178563"/>
          <body name="head_1_link" pos="0 -0.42316 0" quat="0.707107 0.707107 0 0">
            <inertial pos="0.014823 -0.000253 -0.008383" quat="0.68541 -0.106827 -0.0683157 0.717031" mass="0.646763" diaginertia="0.00127359 0.00117787 0.00112854"/>
            <body name="head_2_link" pos="0.0445 0 0" quat="0.707107 -0.707107 0 0">
              <inertial pos="-0.023981 -0.10059 0.000294" quat="0.395505 0.533717 0.48479 0.568946" mass="0.920999" diaginertia="0.00633952 0.00620673 0.00596575"/>
              <site name="head" size="0.01" pos="0 -0.1 0" group="4"/>
            </body>
          </body>
          <body name="arm_left_1_link" pos="0 -0.31827 0" quat="0.12738 0.967549 0.216363 -0.0284847">
            <inertial pos="0.00701 -0.00011 -0.18627" quat="0.992396 0.0211113 0.121254 -0.00108005" mass="1.53614" diaginertia="0.00217753 0.00157498 0.00147279"/>
            <body name="arm_left_2_link" pos="0 0 -0.21749" quat="0.683177 0.182398 0.683177 0.182398">
              <inertial pos="0.0252 -0.0627 -0.0175" quat="0.275467 0.6746 -0.385746 0.565891" mass="1.66" diaginertia="0.00251775 0.00192164 0.00163202"/>
              <body name="arm_left_3_link" pos="0.02 -0.142 0" quat="0.707107 -0.707107 0 0">
                <inertial pos="0.0024 -0.0245 -0.0573" quat="0.906586 0.400625 0.129689 -0.0279704" mass="1.71" diaginertia="0.00270956 0.00216022 0.00189812"/>
                <body name="arm_left_4_link" pos="0 -0.02 -0.088" quat="0.639756 -0.301185 -0.639756 0.301185">
                  <inertial pos="-0.0342 0.0241 0.0165" quat="0.106939 0.755447 -0.136295 0.631892" mass="1.27" diaginertia="0.0022479 0.0016142 0.00120249"/>
                  <body name="arm_left_5_link" pos="-0.088 0.02 0" quat="0.707107 0 0.707107 0">
                    <inertial pos="0.0067 0.0071 -0.0705" quat="0.999997 -0.000432696 0.00225059 -0.000372116" mass="1.23" diaginertia="0.00115561 0.00091494 0.00065798"/>
                    <body name="arm_left_6_link" pos="0 0 -0.15" quat="0.707107 0.707107 0 0">
                      <inertial pos="-5e-05 -0.00252 -7e-05" quat="0.714669 0.698869 0.0201625 -0.0205749" mass="0.41597" diaginertia="3.65187e-05 3.42051e-05 2.67032e-05"/>
                      <body name="arm_left_7_link" quat="0.707107 -0.707107 0 0">
                        <inertial pos="0.00138723 -0.00133589 -0.0950026" quat="0.999612 -0.00546834 -0.00841116 0.0259986" mass="1.08326" diaginertia="0.00373975 0.00358237 0.000311991"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
          <body name="arm_right_1_link" pos="0 -0.31827 0" quat="-0.12738 0.967549 0.216363 0.0284847">
            <inertial pos="0.00701 -0.00011 0.18627" quat="0.992396 -0.0211113 -0.121254 -0.00108005" mass="1.53614" diaginertia="0.00217753 0.00157498 0.00147279"/>
            <body name="arm_right_2_link" pos="0 0 0.21749" quat="0.683177 -0.182398 -0.683177 0.182398">
              <inertial pos="0.0252 -0.0627 0.0175" quat="0.385746 0.565891 -0.275467 0.6746" mass="1.66" diaginertia="0.00251775 0.00192164 0.00163202"/>
              <body name="arm_right_3_link" pos="0.02 -0.142 0" quat="0.707107 0.707107 0 0">
                <inertial pos="0.0024 -0.0245 0.0573" quat="0.400625 0.906586 -0.0279704 0.129689" mass="1.71" diaginertia="0.00270956 0.00216022 0.00189812"/>
                <body name="arm_right_4_link" pos="0 -0.02 0.088" quat="0.639756 0.301185 0.639756 0.301185">
                  <inertial pos="-0.0342 0.0241 -0.0165" quat="0.136295 0.631892 -0.106939 0.755447" mass="1.27" diaginertia="0.0022479 0.0016142 0.00120249"/>
                  <body name="arm_right_5_link" pos="-0.088 0.02 0" quat="0.707107 0 -0.707107 0">
                    <inertial pos="0.0067 0.0071 0.0705" quat="0.999997 0.000432696 -0.00225059 -0.000372116" mass="1.23" diaginertia="0.00115561 0.00091494 0.00065798"/>
                    <body name="arm_right_6_link" pos="0 0 0.15" quat="0.707107 -0.707107 0 0">
                      <inertial pos="-5e-05 -0.00252 7e-05" quat="0.698869 0.714669 -0.0205749 0.0201625" mass="0.41597" diaginertia="3.65187e-05 3.42051e-05 2.67032e-05"/>
                      <body name="arm_right_7_link" quat="0.707107 0.707107 0 0">
                        <inertial pos="0.00138723 -0.00133589 0.0950026" quat="0.999612 0.00546834 0.00841116 0.0259986" mass="1.08326" diaginertia="0.00373975 0.00358237 0.000311991"/>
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
    <body name="deck" pos="-0.0774177 -0.12 0.086">
      <inertial pos="0 0 0" quat="0 0.707107 0 0.707107" mass="1.8" diaginertia="0.102615 0.0960216 0.0066366"/>
      <joint name="deck_free" type="free"/>
      <geom name="deck" size="0.4 0.105 0.006" type="box" contype="0" conaffinity="3" group="3" friction="1.5" rgba="0.8 0.3 0.3 0.4" density="0"/>
      <site name="deck" size="0.01" group="4"/>
      <body name="front_truck" pos="0.18 0 -0.059">
        <inertial pos="0 0 0" quat="0.707107 0.707107 0 0" mass="0.22" diaginertia="0.000546333 0.000546333 3.3e-05"/>
        <joint name="front_truck_pivot" stiffness="40" range="-0.35 0.35" damping="1" axis="0.707107 0 0.707107" limited="true"/>
        <body name="front_left_wheel" pos="0 0.085 0">
          <inertial pos="0 0 0" quat="0.707107 0 0 0.707107" mass="0.12" diaginertia="4.374e-05 3.211e-05 3.211e-05"/>
          <joint name="front_left_wheel_spin" damping="2e-05" axis="0 1 0"/>
          <geom name="front_left_wheel" size="0.027" contype="0" condim="6" group="3" friction="0.9 0.001 0.000216" rgba="0.8 0.3 0.3 0.4" density="0"/>
        </body>
        <body name="front_right_wheel" pos="0 -0.085 0">
          <inertial pos="0 0 0" quat="0.707107 0 0 0.707107" mass="0.12" diaginertia="4.374e-05 3.211e-05 3.211e-05"/>
          <joint name="front_right_wheel_spin" damping="2e-05" axis="0 1 0"/>
          <geom name="front_right_wheel" size="0.027" contype="0" condim="6" group="3" friction="0.9 0.001 0.000216" rgba="0.8 0.3 0.3 0.4" density="0"/>
        </body>
      </body>
      <body name="rear_truck" pos="-0.18 0 -0.059">
        <inertial pos="0 0 0" quat="0.707107 0.707107 0 0" mass="0.22" diaginertia="0.000546333 0.000546333 3.3e-05"/>
        <joint name="rear_truck_pivot" stiffness="40" range="-0.35 0.35" damping="1" axis="-0.707107 0 0.707107" limited="true"/>
        <body name="rear_left_wheel" pos="0 0.085 0">
          <inertial pos="0 0 0" quat="0.707107 0 0 0.707107" mass="0.12" diaginertia="4.374e-05 3.211e-05 3.211e-05"/>
          <joint name="rear_left_wheel_spin" damping="2e-05" axis="0 1 0"/>
          <geom name="rear_left_wheel" size="0.027" contype="0" condim="6" group="3" friction="0.9 0.001 0.000216" rgba="0.8 0.3 0.3 0.4" density="0"/>
        </body>
        <body name="rear_right_wheel" pos="0 -0.085 0">
          <inertial pos="0 0 0" quat="0.707107 0 0 0.707107" mass="0.12" diaginertia="4.374e-05 3.211e-05 3.211e-05"/>
          <joint name="rear_right_wheel_spin" damping="2e-05" axis="0 1 0"/>
          <geom name="rear_right_wheel" size="0.027" contype="0" condim="6" group="3" friction="0.9 0.001 0.000216" rgba="0.8 0.3 0.3 0.4" density="0"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="leg_left_1" joint="leg_left_1_joint" ctrlrange="-0.785398 0.523599" ctrllimited="true" forcelimited="true" forcerange="-50.69 50.69" input="pos" biastype="affine" gainprm="3000" biasprm="0 -3000 -10"/>
    <general name="leg_left_2" joint="leg_left_2_joint" ctrlrange="-0.261799 0.523599" ctrllimited="true" forcelimited="true" forcerange="-71.4 71.4" input="pos" biastype="affine" gainprm="3000" biasprm="0 -3000 -10"/>
    <general name="leg_left_3" joint="leg_left_3_joint" ctrlrange="-1.74533 0.785398" ctrllimited="true" forcelimited="true" forcerange="-62.9 62.9" input="pos" biastype="affine" gainprm="3000" biasprm="0 -3000 -10"/>
    <general name="leg_left_4" joint="leg_left_4_joint" ctrlrange="0 2.61799" ctrllimited="true" forcelimited="true" forcerange="-140.4 140.4" input="pos" biastype="affine" gainprm="3000" biasprm="0 -3000 -10"/>
    <general name="leg_left_5" joint="leg_left_5_joint" ctrlrange="-1.309 0.785398" ctrllimited="true" forcelimited="true" forcerange="-91.6 91.6" input="pos" biastype="affine" gainprm="3000" biasprm="0 -3000 -10"/>
    <general name="leg_left_6" joint="leg_left_6_joint" ctrlrange="-0.523599 0.261799" ctrllimited="true" forcelimited="true" forcerange="-71.48 71.48" input="pos" biastype="affine" gainprm="3000" biasprm="0 -3000 -10"/>
    <general name="leg_right_1" joint="leg_right_1_joint" ctrlrange="-0.523599 0.785398" ctrllimited="true" forcelimited="true" forcerange="-50.69 50.69" input="pos" biastype="affine" gainprm="3000" biasprm="0 -3000 -10"/>
    <general name="leg_right_2" joint="leg_right_2_joint" ctrlrange="-0.523599 0.261799" ctrllimited="true" forcelimited="true" forcerange="-71.4 71.4" input="pos" biastype="affine" gainprm="3000" biasprm="0 -3000 -10"/>
    <general name="leg_right_3" joint="leg_right_3_joint" ctrlrange="-1.74533 0.785398" ctrllimited="true" forcelimited="true" forcerange="-62.9 62.9" input="pos" biastype="affine" gainprm="3000" biasprm="0 -3000 -10"/>
    <general name="leg_right_4" joint="leg_right_4_joint" ctrlrange="0 2.61799" ctrllimited="true" forcelimited="true" forcerange="-140.4 140.4" input="pos" biastype="affine" gainprm="3000" biasprm="0 -3000 -10"/>
    <general name="leg_right_5" joint="leg_right_5_joint" ctrlrange="-1.309 0.785398" ctrllimited="true" forcelimited="true" forcerange="-91.6 91.6" input="pos" biastype="affine" gainprm="3000" biasprm="0 -3000 -10"/>
    <general name="leg_right_6" joint="leg_right_6_joint" ctrlrange="-0.261799 0.523599" ctrllimited="true" forcelimited="true" forcerange="-71.48 71.48" input="pos" biastype="affine" gainprm="3000" biasprm="0 -3000 -10"/>
  </actuator>

  <sensor>
    <gyro site="imu" name="imu_gyro"/>
    <accelerometer site="imu" name="imu_accelerometer"/>
    <velocimeter site="imu" name="imu_velocimeter"/>
    <framepos objtype="site" objname="imu" name="imu_framepos"/>
    <framequat objtype="site" objname="imu" name="imu_framequat"/>
    <framelinvel objtype="site" objname="imu" name="imu_framelinvel"/>
    <frameangvel objtype="site" objname="imu" name="imu_frameangvel"/>
    <framepos objtype="site" objname="head" name="head_framepos"/>
    <framepos objtype="site" objname="left_sole" name="left_sole_framepos"/>
    <framequat objtype="site" objname="left_sole" name="left_sole_framequat"/>
    <framelinvel objtype="site" objname="left_sole" name="left_sole_framelinvel"/>
    <frameangvel objtype="site" objname="left_sole" name="left_sole_frameangvel"/>
    <touch site="left_foot_touch" name="left_foot_touch"/>
    <framepos objtype="site" objname="right_sole" name="right_sole_framepos"/>
    <framequat objtype="site" objname="right_sole" name="right_sole_framequat"/>
    <framelinvel objtype="site" objname="right_sole" name="right_sole_framelinvel"/>
    <frameangvel objtype="site" objname="right_sole" name="right_sole_frameangvel"/>
    <touch site="right_foot_touch" name="right_foot_touch"/>
    <subtreecom body="base_link" name="com_pos"/>
    <subtreelinvel body="base_link" name="com_linvel"/>

    <actuatorfrc actuator="leg_left_1" name="leg_left_1_force"/>

    <actuatorfrc actuator="leg_left_2" name="leg_left_2_force"/>

    <actuatorfrc actuator="leg_left_3" name="leg_left_3_force"/>

    <actuatorfrc actuator="leg_left_4" name="leg_left_4_force"/>

    <actuatorfrc actuator="leg_left_5" name="leg_left_5_force"/>

    <actuatorfrc actuator="leg_left_6" name="leg_left_6_force"/>

    <actuatorfrc actuator="leg_right_1" name="leg_right_1_force"/>

    <actuatorfrc actuator="leg_right_2" name="leg_right_2_force"/>

    <actuatorfrc actuator="leg_right_3" name="leg_right_3_force"/>

    <actuatorfrc actuator="leg_right_4" name="leg_right_4_force"/>

    <actuatorfrc actuator="leg_right_5" name="leg_right_5_force"/>

    <actuatorfrc actuator="leg_right_6" name="leg_right_6_force"/>
    <framepos objtype="site" objname="deck" name="deck_framepos"/>
    <framequat objtype="site" objname="deck" name="deck_framequat"/>
    <framelinvel objtype="site" objname="deck" name="deck_framelinvel"/>
    <frameangvel objtype="site" objname="deck" name="deck_frameangvel"/>
    <jointpos joint="front_truck_pivot" name="front_truck_angle"/>
    <jointpos joint="rear_truck_pivot" name="rear_truck_angle"/>
  </sensor>

  <keyframe>
    <key name="home" qpos="0 0 0.8 1 0 0 0 0 0.0647877 -0.416409 0.895387 -0.478977 -0.0647877 0 -0.0780586 -0.687185 1.44972 -0.762534 0.0780586 -0.0774177 -0.12 0.086 1 0 0 0 0 0 0 0 0 0" ctrl="0 0.0647877 -0.416409 0.895387 -0.478977 -0.0647877 0 -0.0780586 -0.687185 1.44972 -0.762534 0.0780586"/>
  </keyframe>
</mujoco>
