# Parameters of the graph, for every node (`/**`), and the defaults of the run-level switches
# (prompter_common/switches.py reads them from here; the README's switch table shows them).
# run_graph.sh passes this file to each node; the robot profile is passed separately
# (--profile) so one file serves every robot. Quote on/off: YAML would read them as booleans.
# What a switch brings with it is an overlay file beside this one (learned_vision.yaml,
# depth_sensor.yaml), applied on top, Nav2 style.
/**:
  ros__parameters:
    service_timeout: 10.0
    profile: alfred_agent
/sim_bridge:
  ros__parameters:
    depth_sensor: "off"      # on: model the robot's depth camera (an Intel RealSense D435)
/vision:
  ros__parameters:
    mode: gt                 # gt | noisy | learned; depth: the mode's own unless set
    noise_strength: 0.5
/language:
  ros__parameters:
    mode: learned            # learned: parse the instruction text; oracle: the ground-truth parse ("+ gt lang.")
/semantic_map:
  ros__parameters:
    resolution: 0.05
    floor_height: 0.05
    floor_clearing: 0.0
    obstacle_max_depth: -1.0 # -1: the map's whole max_depth
/collocation:
  ros__parameters:
    model: ""                # a .gguf file or model directory; empty: the embedded SmolLM2-135M-Instruct
    prompt: statements       # statements | paper (the paper's sentence after a list of the landmarks)
    pmi_weight: 0.5          # statements: share of the target-free score taken off (0-1)
    encoder: minilm          # statements: the sentence encoder as one more member | off
    shuffles: 20             # paper prompt: landmark orders averaged (the paper's 20)
    contexts: 10             # paper prompt: context sentences before the query (0-10)
/controller:
  ros__parameters:
    search: llm
    inflation_radius: -1.0   # -1: the profile's base radius
    reach: corrected
    interaction_offset: "on"
    reach_margin: 0.0
    instance_ids: stable
    triangulate: "off"
    pieces_by_place: "off"
    put_alias: "off"
    see_through: "off"
    explore_unseen: "on"
    same_word: "on"
    try_where_blocked: "on"
    min_confidence: 0.08     # half the lowest parse confidence of train's goals (every 10th trajectory)
