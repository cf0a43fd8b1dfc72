<?xml version="1.0" encoding="UTF-8"?>
<!--
  fastdds.xml with every socket on the loopback interface: one host alone, no packet on the
  network (the tests: conftest.py). What ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST would do,
  without the shared-memory transport rmw_fastrtps adds under it (fastdds.xml says why that
  matters). Discovery runs over loopback multicast. Everything else must stay as in
  fastdds.xml (test_config.py compares the two).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>vdc_udpv4</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="vdc_participant" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>vdc_udpv4</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
    <data_writer profile_name="vdc_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
