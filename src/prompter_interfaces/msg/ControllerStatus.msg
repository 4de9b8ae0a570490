# What the controller is doing now, for a person watching in RViz or Foxglove.
std_msgs/Header header
string state              # idle, parsing, executing, succeeded, gave_up, cancelled
uint32 subtask_index
Subtask subtask
string planner            # local_adjustment, map_lookup, semantic_search
uint32 step
string message            # why, when it gives up
