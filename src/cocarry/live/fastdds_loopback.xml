<?xml version="1.0" encoding="UTF-8" ?>
<!-- cocarry's Fast DDS profile for `ros2.network: localhost` (the default): the node opens
     UDP on 127.0.0.1 only (discovery and data) and shared memory, nothing on any other
     interface. Other nodes on this machine are found as usual; nodes elsewhere are not. -->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>cocarry_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>cocarry_shared_memory</transport_id>
        <type>SHM</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="cocarry_loopback" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>cocarry_udp_loopback</transport_id>
          <transport_id>cocarry_shared_memory</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
