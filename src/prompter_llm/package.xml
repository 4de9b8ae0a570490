<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>prompter_llm</name>
  <version>0.1.0</version>
  <description>Collocation probabilities p(target | landmark) read off a pretrained language model by prompting.</description>
  <maintainer email="maintainers@prompter-ros2.invalid">Prompter ROS 2 maintainers</maintainer>
  <license>MIT</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>prompter_common</exec_depend>
  <exec_depend>prompter_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-torch</exec_depend>
  <exec_depend>python3-transformers</exec_depend>
  <exec_depend>python3-safetensors</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
