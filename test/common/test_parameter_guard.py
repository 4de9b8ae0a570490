"""rclpy 7.1's set_parameters services, guarded: a request they would fail on (ending the node)
or wrongly grant is answered successful=false with the reason; the rest reaches rclpy."""
from __future__ import annotations

import rclpy
from rcl_interfaces.msg import Parameter, ParameterValue
from rcl_interfaces.srv import SetParameters, SetParametersAtomically

from prompter_common.ros.parameter_guard import guard_parameter_services


def _callback(node, kind):
    return next(s for s in node.services if s.srv_type is kind).callback


def test_unknown_types_and_undeclared_names_are_refused(ros_context):
    node = rclpy.create_node("guarded", context=ros_context)
    try:
        node.declare_parameter("speed", 1.0)
        guard_parameter_services(node)
        unknown = Parameter(name="speed", value=ParameterValue(type=200))
        empty = Parameter(name="", value=ParameterValue(type=3, double_value=2.0))
        good = Parameter(name="speed", value=ParameterValue(type=3, double_value=2.0))
        set_one = _callback(node, SetParameters)
        results = set_one(SetParameters.Request(parameters=[unknown, empty, good]), SetParameters.Response()).results
        assert [r.successful for r in results] == [False, False, True]
        assert results[0].reason == "parameter 'speed': unknown type 200"
        assert results[1].reason == "parameter '' is not declared"    # rclpy alone declares it
        assert node.get_parameter("speed").value == 2.0 and not node.has_parameter("")
        set_all = _callback(node, SetParametersAtomically)
        result = set_all(SetParametersAtomically.Request(parameters=[good, unknown]),
                         SetParametersAtomically.Response()).result
        assert not result.successful and "unknown type 200" in result.reason
    finally:
        node.destroy_node()
