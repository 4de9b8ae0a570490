# Parameters of the graph, for every node (`/**`). run_graph.sh passes this file to each node;
# the robot profile is passed separately (--profile) so one file serves every robot.
/**:
  ros__parameters:
    service_timeout: 10.0
/vision:
  ros__parameters:
    mode: gt
/language:
  ros__parameters:
    mode: learned        # learned: parse the instruction text; oracle: the ground-truth parse ("+ gt lang.")
/semantic_map:
  ros__parameters:
    resolution: 0.05
/collocation:
  ros__parameters:
    model: ""            # a .gguf file or model directory; empty: the embedded SmolLM2-135M-Instruct
    shuffles: 20         # landmark orders averaged (the paper's 20)
    contexts: 10         # context sentences before the query (0-10)
