<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS 2.14 profile of the project's processes: data over shared memory, every socket on 127.0.0.1.

  Selected by FASTRTPS_DEFAULT_PROFILES_FILE (the variable Fast DDS 2.x reads) together with
  ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT (scripts/env.sh, rotor_monitor/ros/dds_env.py). Not with
  LOCALHOST: for LOCALHOST, rmw_fastrtps (Jazzy) adds a shared-memory and a UDPv4 transport of its own,
  with no interface whitelist, after this profile is loaded; that UDPv4 transport binds 0.0.0.0.

  - Transports: shared memory and UDPv4 whitelisted to 127.0.0.1 (the same pair rmw_fastrtps uses for
    LOCALHOST, with the same 32 initial-peer ports), no built-in transports (so FASTDDS_BUILTIN_TRANSPORTS
    has no effect while this profile is loaded), no UDPv6, no TCP. Between processes of one machine
    Fast DDS sends user data over shared memory; discovery goes over UDP on 127.0.0.1.
  - Discovery: unicast on 127.0.0.1 only (a unicast metatraffic locator, so no multicast locator is
    created), initial peers 127.0.0.1: the participants of this machine at ports 7410 + 2 n.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>rotor_monitor_shm</transport_id>
      <type>SHM</type>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>rotor_monitor_udp_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
      <maxInitialPeersRange>32</maxInitialPeersRange>
    </transport_descriptor>
  </transport_descriptors>

  <participant profile_name="rotor_monitor_loopback" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>rotor_monitor_shm</transport_id>
        <transport_id>rotor_monitor_udp_loopback</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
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
    </rtps>
  </participant>
</profiles>
