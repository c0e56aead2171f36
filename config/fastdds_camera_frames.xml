<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS profile for a process that publishes camera frames (a camera driver, field_sim, bag_replay).

     A subscriber on the same machine reads each message from its publisher's shared-memory segment,
     0.5 MB by default: a 640 x 480 rgb8 image is 0.9 MB. With the default, terrain_layer received about
     two thirds of a 20 Hz colour stream while it ran inference (the rest lost to the reliable protocol's
     repairs); with this 16 MB segment it received every frame. UDP stays on the loopback interface, as
     ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST asks; for a camera on another machine, replace the whitelist.

     Give it to the process as FASTRTPS_DEFAULT_PROFILES_FILE (Fast DDS 2, ROS 2 Jazzy) or
     FASTDDS_DEFAULT_PROFILES_FILE (Fast DDS 3); lrm_nav's launcher and launch file do so for its own
     frame publishers. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>lrm_shm_frames</transport_id>
      <type>SHM</type>
      <segment_size>16777216</segment_size>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>lrm_udp_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="lrm_camera_frames" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>lrm_shm_frames</transport_id>
        <transport_id>lrm_udp_loopback</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
