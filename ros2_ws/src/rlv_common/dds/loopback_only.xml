<?xml version="1.0" encoding="UTF-8"?>
<!-- The bench's Fast DDS profile (docs/interface.md, "The wire: loopback only"): every
     socket of a node binds 127.0.0.1, discovery goes to 127.0.0.1 only, samples between
     processes travel by shared memory. rlv_common.ros_environment points
     FASTRTPS_DEFAULT_PROFILES_FILE here unless the user names a profile of their own, and
     sets ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT: under LOCALHOST rmw_fastrtps adds a
     UDPv4 transport of its own, with no interface allowlist, whose send sockets bind
     0.0.0.0 and every interface's address. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>rlv_shared_memory</transport_id>
        <type>SHM</type>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>rlv_udp_loopback</transport_id>
        <type>UDPv4</type>
        <!-- what rmw_fastrtps gives LOCALHOST: participants a host holds (one per process) -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="rlv_loopback_only" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>rlv_shared_memory</transport_id>
          <transport_id>rlv_udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <!-- a unicast discovery locator and no multicast one: no group is joined -->
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
