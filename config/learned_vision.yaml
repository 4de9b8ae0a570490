# What vision=learned brings with it, unless the run sets these too (prompter_common/switches.py
# applies it on top of default.yaml). The network numbers instances afresh in every frame, and
# its depth errs by about a fifth (AbsRel 0.22 on held-out frames), so:
/controller:
  ros__parameters:
    instance_ids: per_frame  # the policy knows instances by where they lie
    reach_margin: 0.5        # act only when the target looks half a metre nearer than reach...
    triangulate: "on"        # ...unless its rays over several frames place it (near objects read up to 1.7x too far)
    pieces_by_place: "on"    # a sliced piece is whatever pickupable lies where the robot cut (the network never saw one)
    put_alias: "on"          # an object put down is also what the network called what appeared there (a heated slice looks like a candle)
    see_through: "on"        # no obstacle on the line of sight to a target its rays placed (depth that read it at half its range drew them)
/semantic_map:
  ros__parameters:
    floor_height: 0.25       # the floor read 3% too near at 3 m lies 5 cm above it: an obstacle in a 5 cm band
    floor_clearing: 1.0      # the floor seen in a cell again clears it
    obstacle_max_depth: 2.0  # obstacles from points read nearer than 2 m only (without these two, 74% of an episode's free cells were obstacles)
