# What depth=sensor brings with it: the simulator models the robot's depth camera.
/sim_bridge:
  ros__parameters:
    depth_sensor: "on"
