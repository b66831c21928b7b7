<?xml version="1.0"?>
<!--
  tether-quad: a delivery-class quadrotor for Tether's flight simulation (project-owned).

  Stated figures (SI; JSBSim converts the units given in the attributes):
    take-off mass        18 kg (14 kg airframe + batteries, 4 kg payload)
    rotor layout         X quad, 0.65 m arms, 4 x 0.81 m (32 in) rotors
    maximum thrust       353 N total (2.0 x weight), motor/rotor lag 40 ms
    roll/pitch moments   +-40 N m (differential thrust), yaw +-8 N m (rotor torque)
    drag                 isotropic body drag, C_D * S = 0.32 m^2 (1.0 x 0.32 m^2 reference)
    tilt limit           35 deg (set by the controller in flightsim/control.py)
    top speed            22 m/s level: drag 0.5 * 1.225 * 22^2 * 0.32 = 95 N needs 28 deg tilt,
                         leaving 7 deg of tilt for control; at the 35 deg limit the drag
                         balance is 25 m/s.
    inertia              Ixx = Iyy = 1.2 kg m^2, Izz = 2.2 kg m^2

  The thrust is a BODY-frame external force along -z whose magnitude (lbf) the attitude
  controller below sets; roll, pitch and yaw are external moments (lbf ft). The cascade's
  inner loops (attitude -> body rate -> moment) run here in <flight_control> at the JSBSim
  rate; the outer loops (path -> velocity -> acceleration -> attitude and thrust) are
  Python (flightsim/control.py), which writes the tether/mr/* command properties.
-->
<fdm_config name="tether-quad" version="2.0" release="ALPHA"
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:noNamespaceSchemaLocation="http://jsbsim.sourceforge.net/JSBSim.xsd">

  <fileheader>
    <author>Tether project</author>
    <description>Delivery-class quadrotor with external thrust and moments</description>
    <version>1.0</version>
  </fileheader>

  <metrics>
    <wingarea unit="M2"> 0.32 </wingarea>
    <wingspan unit="M"> 1.8 </wingspan>
    <chord unit="M"> 0.18 </chord>
    <htailarea unit="M2"> 0 </htailarea>
    <htailarm unit="M"> 0 </htailarm>
    <vtailarea unit="M2"> 0 </vtailarea>
    <vtailarm unit="M"> 0 </vtailarm>
    <location name="AERORP" unit="M"> <x> 0 </x> <y> 0 </y> <z> 0 </z> </location>
    <location name="EYEPOINT" unit="M"> <x> 0 </x> <y> 0 </y> <z> 0 </z> </location>
    <location name="VRP" unit="M"> <x> 0 </x> <y> 0 </y> <z> 0 </z> </location>
  </metrics>

  <mass_balance>
    <ixx unit="KG*M2"> 1.2 </ixx>
    <iyy unit="KG*M2"> 1.2 </iyy>
    <izz unit="KG*M2"> 2.2 </izz>
    <emptywt unit="KG"> 18.0 </emptywt>
    <location name="CG" unit="M"> <x> 0 </x> <y> 0 </y> <z> 0 </z> </location>
  </mass_balance>

  <ground_reactions>
    <contact type="STRUCTURE" name="SKID_FRONT_LEFT">
      <location unit="M"> <x> 0.35 </x> <y> -0.35 </y> <z> -0.35 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <spring_coeff unit="N/M"> 4000 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 400 </damping_coeff>
    </contact>
    <contact type="STRUCTURE" name="SKID_FRONT_RIGHT">
      <location unit="M"> <x> 0.35 </x> <y> 0.35 </y> <z> -0.35 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <spring_coeff unit="N/M"> 4000 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 400 </damping_coeff>
    </contact>
    <contact type="STRUCTURE" name="SKID_REAR_LEFT">
      <location unit="M"> <x> -0.35 </x> <y> -0.35 </y> <z> -0.35 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <spring_coeff unit="N/M"> 4000 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 400 </damping_coeff>
    </contact>
    <contact type="STRUCTURE" name="SKID_REAR_RIGHT">
      <location unit="M"> <x> -0.35 </x> <y> 0.35 </y> <z> -0.35 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <spring_coeff unit="N/M"> 4000 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 400 </damping_coeff>
    </contact>
  </ground_reactions>

  <external_reactions>
    <force name="thrust" frame="BODY">
      <location unit="M"> <x> 0 </x> <y> 0 </y> <z> 0 </z> </location>
      <direction> <x> 0 </x> <y> 0 </y> <z> -1 </z> </direction>
    </force>
    <moment name="roll" frame="BODY">
      <direction> <x> 1 </x> <y> 0 </y> <z> 0 </z> </direction>
    </moment>
    <moment name="pitch" frame="BODY">
      <direction> <x> 0 </x> <y> 1 </y> <z> 0 </z> </direction>
    </moment>
    <moment name="yaw" frame="BODY">
      <direction> <x> 0 </x> <y> 0 </y> <z> 1 </z> </direction>
    </moment>
  </external_reactions>

  <propulsion/>

  <flight_control name="tether-quad attitude">
    <property value="0"> tether/mr/roll-cmd-rad </property>
    <property value="0"> tether/mr/pitch-cmd-rad </property>
    <property value="0"> tether/mr/yaw-rate-cmd-rps </property>
    <property value="39.68"> tether/mr/thrust-cmd-lbs </property>

    <channel name="Thrust">
      <!-- 2.0 x weight = 353 N = 79.4 lbf; rotor spin-up lag 40 ms -->
      <lag_filter name="tether/mr/thrust-lagged-lbs">
        <input> tether/mr/thrust-cmd-lbs </input>
        <c1> 25 </c1>
      </lag_filter>
      <pure_gain name="tether/mr/thrust-lbs">
        <input> tether/mr/thrust-lagged-lbs </input>
        <gain> 1 </gain>
        <clipto> <min> 0 </min> <max> 79.4 </max> </clipto>
        <output> external_reactions/thrust/magnitude </output>
      </pure_gain>
    </channel>

    <channel name="Roll">
      <summer name="tether/mr/roll-error-rad">
        <input> tether/mr/roll-cmd-rad </input>
        <input> -attitude/phi-rad </input>
      </summer>
      <pure_gain name="tether/mr/p-cmd-rps">
        <input> tether/mr/roll-error-rad </input>
        <gain> 7.0 </gain>
        <clipto> <min> -3.0 </min> <max> 3.0 </max> </clipto>
      </pure_gain>
      <summer name="tether/mr/p-error-rps">
        <input> tether/mr/p-cmd-rps </input>
        <input> -velocities/p-rad_sec </input>
      </summer>
      <!-- Ixx = 0.885 slug ft^2; rate-loop bandwidth about 25 rad/s; +-40 N m = 29.5 lbf ft -->
      <pid name="tether/mr/roll-moment-lbsft">
        <input> tether/mr/p-error-rps </input>
        <kp> 22.0 </kp>
        <ki> 20.0 </ki>
        <kd> 0.0 </kd>
        <clipto> <min> -29.5 </min> <max> 29.5 </max> </clipto>
        <output> external_reactions/roll/magnitude-lbsft </output>
      </pid>
    </channel>

    <channel name="Pitch">
      <summer name="tether/mr/pitch-error-rad">
        <input> tether/mr/pitch-cmd-rad </input>
        <input> -attitude/theta-rad </input>
      </summer>
      <pure_gain name="tether/mr/q-cmd-rps">
        <input> tether/mr/pitch-error-rad </input>
        <gain> 7.0 </gain>
        <clipto> <min> -3.0 </min> <max> 3.0 </max> </clipto>
      </pure_gain>
      <summer name="tether/mr/q-error-rps">
        <input> tether/mr/q-cmd-rps </input>
        <input> -velocities/q-rad_sec </input>
      </summer>
      <pid name="tether/mr/pitch-moment-lbsft">
        <input> tether/mr/q-error-rps </input>
        <kp> 22.0 </kp>
        <ki> 20.0 </ki>
        <kd> 0.0 </kd>
        <clipto> <min> -29.5 </min> <max> 29.5 </max> </clipto>
        <output> external_reactions/pitch/magnitude-lbsft </output>
      </pid>
    </channel>

    <channel name="Yaw">
      <summer name="tether/mr/r-error-rps">
        <input> tether/mr/yaw-rate-cmd-rps </input>
        <input> -velocities/r-rad_sec </input>
      </summer>
      <!-- Izz = 1.62 slug ft^2; +-8 N m = 5.9 lbf ft -->
      <pid name="tether/mr/yaw-moment-lbsft">
        <input> tether/mr/r-error-rps </input>
        <kp> 8.0 </kp>
        <ki> 4.0 </ki>
        <kd> 0.0 </kd>
        <clipto> <min> -5.9 </min> <max> 5.9 </max> </clipto>
        <output> external_reactions/yaw/magnitude-lbsft </output>
      </pid>
    </channel>
  </flight_control>

  <aerodynamics>
    <axis name="DRAG">
      <function name="aero/force/drag_body">
        <description>Isotropic body drag, C_D = 1.0 on the 0.32 m^2 reference</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <value> 1.0 </value>
        </product>
      </function>
    </axis>
    <axis name="ROLL">
      <function name="aero/moment/roll_damping">
        <description>Rotor and airframe roll damping, 0.5 N m per rad/s</description>
        <product>
          <property> velocities/p-aero-rad_sec </property>
          <value> -0.37 </value>
        </product>
      </function>
    </axis>
    <axis name="PITCH">
      <function name="aero/moment/pitch_damping">
        <product>
          <property> velocities/q-aero-rad_sec </property>
          <value> -0.37 </value>
        </product>
      </function>
    </axis>
    <axis name="YAW">
      <function name="aero/moment/yaw_damping">
        <product>
          <property> velocities/r-aero-rad_sec </property>
          <value> -0.37 </value>
        </product>
      </function>
    </axis>
  </aerodynamics>
</fdm_config>
