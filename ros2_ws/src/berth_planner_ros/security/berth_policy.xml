<?xml version="1.0" encoding="UTF-8"?>
<!--
  SROS2 access-control policy of the berth planner (docs/ros_interface.md, "SROS2 enclaves").
  Only the planner may publish `plan`; only the plan tracker may publish
  `actuator_commands`; only the ship (the mock ship, or a real ship's driver in its enclave)
  may publish `odom`, `wind`, `current`, `actuators`, `plan_followed` and `/clock`; only the
  plan tracker may publish `lost_actuators`; an operator may ask
  for replans and send berth goals. Turn it into a keystore with
    ros2 security generate_artifacts -k KEYSTORE -p berth_policy.xml
  (security/make_keystore.sh does that) and start each node in its enclave (the ROS
  argument "enclave", e.g. /berth/planner). Node names are the nodes' defaults, in
  namespace "/".
-->
<policy version="0.2.0">
  <enclaves>
    <enclave path="/berth/planner">
      <profiles>
        <profile ns="/" node="berth_planner">
          <topics publish="ALLOW">
            <topic>plan</topic>
            <topic>plan_path</topic>
            <topic>port_markers</topic>
            <topic>diagnostics</topic>
            <topic>rosout</topic>
            <topic>parameter_events</topic>
            <topic>~transition_event</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>odom</topic>
            <topic>wind</topic>
            <topic>current</topic>
            <topic>actuators</topic>
            <topic>plan_followed</topic>
            <topic>lost_actuators</topic>
            <topic>berth_goal</topic>
            <topic>clock</topic>
            <topic>parameter_events</topic>
          </topics>
          <services reply="ALLOW">
            <service>replan</service>
            <service>~change_state</service>
            <service>~get_state</service>
            <service>~get_available_states</service>
            <service>~get_available_transitions</service>
            <service>~get_transition_graph</service>
            <service>~describe_parameters</service>
            <service>~get_parameter_types</service>
            <service>~get_parameters</service>
            <service>~list_parameters</service>
            <service>~set_parameters</service>
            <service>~set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/berth/mock_ship">
      <profiles>
        <profile ns="/" node="mock_ship">
          <topics publish="ALLOW">
            <topic>odom</topic>
            <topic>wind</topic>
            <topic>current</topic>
            <topic>actuators</topic>
            <topic>plan_followed</topic>
            <topic>clock</topic>
            <topic>diagnostics</topic>
            <topic>rosout</topic>
            <topic>parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>plan</topic>
            <topic>actuator_commands</topic>
            <topic>parameter_events</topic>
          </topics>
          <services reply="ALLOW">
            <service>~reset</service>
            <service>~describe_parameters</service>
            <service>~get_parameter_types</service>
            <service>~get_parameters</service>
            <service>~list_parameters</service>
            <service>~set_parameters</service>
            <service>~set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/berth/tracker">
      <profiles>
        <profile ns="/" node="plan_tracker">
          <topics publish="ALLOW">
            <topic>actuator_commands</topic>
            <topic>lost_actuators</topic>
            <topic>diagnostics</topic>
            <topic>rosout</topic>
            <topic>parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>plan</topic>
            <topic>plan_followed</topic>
            <topic>odom</topic>
            <topic>actuators</topic>
            <topic>parameter_events</topic>
          </topics>
          <services reply="ALLOW">
            <service>~describe_parameters</service>
            <service>~get_parameter_types</service>
            <service>~get_parameters</service>
            <service>~list_parameters</service>
            <service>~set_parameters</service>
            <service>~set_parameters_atomically</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/berth/operator">
      <profiles>
        <profile ns="/" node="berth_operator">
          <topics publish="ALLOW">
            <topic>berth_goal</topic>
            <topic>rosout</topic>
            <topic>parameter_events</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>plan</topic>
            <topic>plan_path</topic>
            <topic>port_markers</topic>
            <topic>diagnostics</topic>
            <topic>odom</topic>
          </topics>
          <services request="ALLOW">
            <service>replan</service>
            <service>berth_planner/change_state</service>
            <service>berth_planner/get_state</service>
          </services>
        </profile>
      </profiles>
    </enclave>
  </enclaves>
</policy>
