"""The ROS glue the nodes share (rclpy and message types): parameters and switches, QoS, timed
service calls, main(); message <-> numpy conversions; waiting for nodes. The rest of
prompter_common is ROS-free."""
