<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>prompter_eval</name>
  <version>0.1.0</version>
  <description>Evaluation: the benchmark over the graph, the in-process runner, comparisons, recordings, module benches.</description>
  <maintainer email="maintainers@prompter-ros2.invalid">Prompter ROS 2 maintainers</maintainer>
  <license>MIT</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>prompter_common</exec_depend>
  <exec_depend>prompter_interfaces</exec_depend>
  <exec_depend>prompter_sim_bridge</exec_depend>  <!-- episode sets, metrics, failure modes, the world in process -->
  <exec_depend>prompter_controller</exec_depend>  <!-- the policy, run in process -->
  <exec_depend>prompter_mapping</exec_depend>
  <exec_depend>prompter_llm</exec_depend>
  <exec_depend>prompter_perception</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-hypothesis</exec_depend>  <!-- prompter-fuzz draws instructions with it -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-mcap</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <!-- ray, for prompter-benchmark --engine ray only, comes from requirements.lock -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
