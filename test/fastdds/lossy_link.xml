<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS profile for an rclpy / rclcpp process on a lossy link (used by
     test/test_lossy_link.py; a user sets FASTRTPS_DEFAULT_PROFILES_FILE to a
     file like it). Fast DDS's default writer heartbeat period is 3 s, and a
     reliable reader that lost a sample only asks for it again after the next
     heartbeat: a lost request waits up to 3 s for its repair. 50 ms makes it
     50 ms, for a few more 60-byte packets a second per writer. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <data_writer profile_name="lossy_link_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>50000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
