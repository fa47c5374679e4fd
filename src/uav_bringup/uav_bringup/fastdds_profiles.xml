<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS defaults for the stack's processes (uav-launch sets FASTRTPS_DEFAULT_PROFILES_FILE to
     this file unless the caller set it). A restarted node's inputs otherwise arrive 0.3-0.9 s after
     its discovery: a new participant announces itself every 100 ms, and a reliable writer sends a
     late joiner its latched sample (the goal, /gbs) only after a heartbeat exchange. Here the first
     ten announcements go out 20 ms apart and writers heartbeat every 100 ms. docs/reliability.md. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="default_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <initialAnnouncements>
              <count>10</count>
              <period><nanosec>20000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <data_writer profile_name="default_writer" is_default_profile="true">
      <times>
        <initialHeartbeatDelay><nanosec>1000000</nanosec></initialHeartbeatDelay>
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
    <data_reader profile_name="default_reader" is_default_profile="true">
      <times>
        <initialAcknackDelay><nanosec>1000000</nanosec></initialAcknackDelay>
      </times>
    </data_reader>
  </profiles>
</dds>
