# tf2's own message (ros2/geometry2, tf2_msgs/msg/TFMessage), rebuilt because no wheel carries
# it; the same package and message name make it the same type on the wire: RViz, Foxglove and
# tf2_ros listeners read /tf and /tf_static from this graph as from any robot.
geometry_msgs/TransformStamped[] transforms
