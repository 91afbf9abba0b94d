<?xml version="1.0" encoding="UTF-8" ?>
<!--
  The Fast DDS profile of every process the project starts that joins a ROS domain (the nodes,
  the launcher and its domain look, the topic tools and their graph daemon, bag play, the
  demo): idiotypic_robot/discovery.py points FASTRTPS_DEFAULT_PROFILES_FILE here unless it is
  set already (then yours is used as it is).

  One change from Fast DDS's defaults: each participant announces itself every 0.1 s instead
  of every 3 s. With ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST a participant that joins a
  domain is often found by the others only at their next announcement, so the launcher's look
  at its domain, the graph's start and the topic tools' answers wait on it. Measured here (an
  observer, new nodes with one subscription each, started one after another): 0-3.2 s with
  the default period; with 0.2 s, 9 of 30 new nodes were seen after 100 ms or more, at most
  179 ms after their subscription was made; with 0.1 s, 1 of 60, at most 133 ms. A
  participant of another program (Fast DDS's 3 s default) is still seen up to 3 s after it
  joined.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="idiotypic_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseAnnouncement>
            <sec>0</sec>
            <nanosec>100000000</nanosec>
          </leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
