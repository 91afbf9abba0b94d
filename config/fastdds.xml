<?xml version="1.0" encoding="UTF-8" ?>
<!--
  The Fast DDS profile of every process the project starts that joins a ROS domain (the nodes,
  the launcher and its domain look, the topic tools and their graph daemon, bag play, the
  demo): idiotypic_robot/discovery.py points FASTRTPS_DEFAULT_PROFILES_FILE here unless it is
  set already (then yours is used as it is).

  One change from Fast DDS's defaults: each participant announces itself every 0.2 s instead
  of every 3 s. With ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST a participant that joins a
  domain is found by the others, and finds them, only at their next announcement (measured
  here: 0-3.2 s with the default period, under 0.6 s with this one), so the launcher's look at
  its domain, the graph's start and the topic tools' answers wait on it. A participant of
  another program (Fast DDS's 3 s default) is still seen up to 3 s after it joined.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="idiotypic_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseAnnouncement>
            <sec>0</sec>
            <nanosec>200000000</nanosec>
          </leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
