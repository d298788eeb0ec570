<?xml version="1.0" encoding="UTF-8" ?>
<!-- The test session's Fast DDS participants (test/conftest.py): UDPv4 on the loopback interface
     only, unicast discovery to 127.0.0.1, no multicast, no shared memory.

     Why not rmw's ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST: it brings Fast DDS 2.14's shared-memory
     transport back whatever the profile says, and that transport segfaulted in participant deletion
     after a peer had been SIGKILLed (SharedMemChannelResource::release, about 1 in 50 probe closes in
     a stress loop; once in a CI run), and every SIGKILLed participant leaves its segments in
     /dev/shm. The tests kill nodes on purpose. Nodes started by users keep rmw's defaults. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>udp_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
      <maxInitialPeersRange>32</maxInitialPeersRange>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="sit_test_udp_loopback" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>udp_loopback</transport_id>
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
