<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile of every node of the suite (docs/realtime.md, "Network").
  config/dds.env names it (FASTRTPS_DEFAULT_PROFILES_FILE): tools/rosenv exports it and the
  launch file sets it. fastdds_localhost.xml is the same with the loopback whitelist, for
  one host alone (the tests).

  UDPv4 only, no shared memory. Measured: with Fast DDS's default transports (shared memory
  and UDP), a publisher whose subscriber was SIGKILLed blocked in publish() for 1 s at a time
  (Fast DDS's shared-memory port health check), up to 3 s in a row; that stalled the plant's
  and the bridge's 1 kHz loop and their valve dead-man (docs/faults.md).

  4 MiB socket buffers instead of the kernel's default (net.core.rmem_default, 208 KiB
  here), which the kernel caps at net.core.rmem_max / wmem_max (raise both on a rig,
  docs/realtime.md). Estimate, measured: bench/bench_recorder.py under the background load at
  the rig's priorities; at the publisher's top rate (about 24 000 msg/s) the recorder lost a
  quarter of the messages with the default buffers (Udp RcvbufErrors) and none with these
  (docs/benchmarks.md).

  rmw_fastrtps adds its own shared-memory transport under ROS_AUTOMATIC_DISCOVERY_RANGE=
  LOCALHOST whatever this file says, so the suite keeps to localhost with the whitelist of
  fastdds_localhost.xml instead.

  Every writer's heartbeat every 100 ms instead of Fast DDS's 3 s (the default data_writer
  profile; rmw_fastrtps sets the ROS QoS over it and leaves its timing). Estimate, measured
  (docs/realtime.md, "The heartbeat"): with 3 s, a reliable 1 kHz writer
  with the 1000-deep history of topics.DATA_QOS had its readers' acknowledgements come in
  for a whole history at once, and its process's receive thread spent 2-3 ms taking the
  acknowledged samples out of it (perf: WriterHistory::matches_change, find_change_nts)
  while the writer waited: about three times a second the plant's tick stalled 2-5 ms and
  the loop lost ticks, and under the background load the period's maximum was 6-54 ms.
  With 100 ms, in the same run: 2.7-3.4 ms, no tick lost, no dead-man event.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>vdc_udpv4</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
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
