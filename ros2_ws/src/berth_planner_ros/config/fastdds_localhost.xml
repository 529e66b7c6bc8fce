<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile that keeps all DDS traffic on this machine: shared memory plus UDPv4 bound
  to 127.0.0.1 only, no built-in transports (so no multicast on the network), and discovery
  through unicast initial peers on loopback. Use together with
  ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST:
    export FASTRTPS_DEFAULT_PROFILES_FILE=<install>/share/berth_planner_ros/config/fastdds_localhost.xml
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>berth_shm</transport_id>
      <type>SHM</type>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>berth_udp_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
      <maxInitialPeersRange>32</maxInitialPeersRange>
    </transport_descriptor>
  </transport_descriptors>

  <participant profile_name="berth_localhost_only" is_default_profile="true">
    <rtps>
      <useBuiltinTransports>false</useBuiltinTransports>
      <userTransports>
        <transport_id>berth_shm</transport_id>
        <transport_id>berth_udp_loopback</transport_id>
      </userTransports>
      <builtin>
        <discovery_config>
          <initialAnnouncements>
            <count>10</count>
            <period>
              <sec>0</sec>
              <nanosec>100000000</nanosec>
            </period>
          </initialAnnouncements>
        </discovery_config>
        <metatrafficUnicastLocatorList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </metatrafficUnicastLocatorList>
        <initialPeersList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </initialPeersList>
      </builtin>
      <defaultUnicastLocatorList>
        <locator>
          <udpv4>
            <address>127.0.0.1</address>
          </udpv4>
        </locator>
      </defaultUnicastLocatorList>
    </rtps>
  </participant>
</profiles>
