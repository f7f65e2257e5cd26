<?xml version="1.0"?>
<mavlink>
  <!-- TORK AUV dialect: the plant <-> autopilot HIL link and the ground-station extras.     -->
  <!-- mavlink ID range: 47800 - 47899, used by no dialect shipped with pymavlink (tested:    -->
  <!-- tests/test_protocol_mavlink.py scans every XML in pymavlink's dialects).                -->
  <!-- common.xml, standard.xml and minimal.xml beside this file are verbatim copies of those  -->
  <!-- shipped with pymavlink 2.4.50, so the generated code depends only on this repository.   -->
  <!-- Units are SI; angles in radians; body frame forward-starboard-down, NED earth frame.    -->
  <!-- HIL_ACTUATOR_CONTROLS (common.xml) carries controls[0..3] normalized to -1..1: X_prop  -->
  <!-- / 64 N, K_prop / 6.5 N m, delta_s and delta_r / 40 deg (protocol/README.md, "MAVLink"). -->
  <include>common.xml</include>
  <version>1</version>
  <enums>
    <enum name="TORK_AP_MODE">
      <description>Autopilot mode (the CAN AP_Status.Mode table).</description>
      <entry value="0" name="TORK_AP_MODE_INIT">
        <description>Starting, no command output yet.</description>
      </entry>
      <entry value="1" name="TORK_AP_MODE_RUNNING">
        <description>Controllers running.</description>
      </entry>
      <entry value="2" name="TORK_AP_MODE_FAILSAFE">
        <description>Failsafe: neutral fins, zero thrust.</description>
      </entry>
      <entry value="3" name="TORK_AP_MODE_STOPPED">
        <description>Stopped on request.</description>
      </entry>
    </enum>
    <enum name="TORK_FAILSAFE_CAUSE">
      <description>Why the autopilot is in failsafe (the CAN AP_Status.FailsafeCause table).</description>
      <entry value="0" name="TORK_FAILSAFE_CAUSE_NONE">
        <description>Not in failsafe.</description>
      </entry>
      <entry value="1" name="TORK_FAILSAFE_CAUSE_SENSOR_TIMEOUT">
        <description>A sensor stream stopped.</description>
      </entry>
      <entry value="2" name="TORK_FAILSAFE_CAUSE_SENSOR_INVALID">
        <description>A sensor reported invalid data.</description>
      </entry>
      <entry value="3" name="TORK_FAILSAFE_CAUSE_LOCKSTEP_LOST">
        <description>Lockstep ticks stopped or went backwards.</description>
      </entry>
      <entry value="4" name="TORK_FAILSAFE_CAUSE_NONFINITE">
        <description>A non-finite value appeared in the controllers.</description>
      </entry>
      <entry value="5" name="TORK_FAILSAFE_CAUSE_OVERRUN">
        <description>The control loop overran its period too often.</description>
      </entry>
      <entry value="6" name="TORK_FAILSAFE_CAUSE_DEPTH_LIMIT">
        <description>Envelope: the sensed depth passed FS_DEPTH_MAX.</description>
      </entry>
      <entry value="7" name="TORK_FAILSAFE_CAUSE_PITCH_LIMIT">
        <description>Envelope: the sensed pitch passed FS_PITCH_MAX.</description>
      </entry>
      <entry value="8" name="TORK_FAILSAFE_CAUSE_SPEED_LOW">
        <description>Envelope: the surge speed fell below FS_SPEED_MIN while submerged.</description>
      </entry>
      <entry value="9" name="TORK_FAILSAFE_CAUSE_SENSOR_IMPLAUSIBLE">
        <description>A sensed value jumped faster than the vehicle can move.</description>
      </entry>
      <entry value="10" name="TORK_FAILSAFE_CAUSE_DUPLICATE_SOURCE">
        <description>A second talker on the link: command or tick frames with interleaved alive counters, a tick going back in time without the restart handshake, or an end marker out of the plant's sequence.</description>
      </entry>
    </enum>
  </enums>
  <messages>
    <message id="47800" name="TORK_HIL_TICK">
      <description>Lockstep tick k from the plant. The plant sends HIL_STATE_QUATERNION and TORK_HIL_NAV for tick k, then this message; the autopilot answers with HIL_ACTUATOR_CONTROLS (flag LOCKSTEP, time_usec equal to this time_usec); the plant advances only then. time_usec going backwards means the plant restarted.</description>
      <field type="uint64_t" name="time_usec" units="us">Absolute simulation time of tick k.</field>
      <field type="uint32_t" name="tick">Tick counter k.</field>
      <field type="uint8_t" name="version">Lockstep protocol version (1).</field>
    </message>
    <message id="47801" name="TORK_HIL_NAV">
      <description>Navigation sensors for tick k that HIL_STATE_QUATERNION lacks: DVL body velocities, depth, local position.</description>
      <field type="uint64_t" name="time_usec" units="us">Simulation time of tick k.</field>
      <field type="uint32_t" name="tick">Tick counter k.</field>
      <field type="float" name="u" units="m/s">Surge velocity u, body x.</field>
      <field type="float" name="v" units="m/s">Sway velocity v, body y.</field>
      <field type="float" name="w" units="m/s">Heave velocity w, body z.</field>
      <field type="float" name="depth" units="m">Depth z, NED down positive.</field>
      <field type="float" name="x" units="m">North position x.</field>
      <field type="float" name="y" units="m">East position y.</field>
    </message>
    <message id="47802" name="TORK_HIL_ACTUATOR_FEEDBACK">
      <description>Measured actuator state for tick k: the four fin angles and the thruster's thrust and torque.</description>
      <field type="uint64_t" name="time_usec" units="us">Simulation time of tick k.</field>
      <field type="uint32_t" name="tick">Tick counter k.</field>
      <field type="float[4]" name="fin_angles" units="rad">Measured fin angles: upper rudder, lower rudder, port stern plane, starboard stern plane; each positive as its paired deflection (delta_r for rudders, delta_s for stern planes).</field>
      <field type="float" name="x_prop">Measured propeller thrust X_prop, N.</field>
      <field type="float" name="k_prop">Measured propeller torque K_prop, N m.</field>
    </message>
    <message id="47803" name="TORK_AP_STATUS">
      <description>Autopilot state for a ground station (the CAN AP_Status frame).</description>
      <field type="uint8_t" name="mode" enum="TORK_AP_MODE">Autopilot mode.</field>
      <field type="uint8_t" name="failsafe_cause" enum="TORK_FAILSAFE_CAUSE">Failsafe cause, NONE when not in failsafe.</field>
      <field type="uint16_t" name="error_flags">Error flags, bit meanings as the CAN AP_Status.ErrorFlags.</field>
      <field type="uint16_t" name="overrun_count">Control loop overruns since start, saturating at 65535.</field>
    </message>
  </messages>
</mavlink>
