"""rclpy 7.1's set_parameters services, made to refuse what they cannot take instead of failing.

Found by ``prompter-fuzz``: a parameter value whose type byte rclpy does not know (200) raises
ValueError inside the service callback, which ends the node (every node: the services come with
rclpy's Node); and a parameter named '' passes rclpy's check for undeclared names (it tests
the names' truth, and '' is false), so anyone on the domain could declare one. Both are now
answered successful=false with the reason, before rclpy sees them.
"""
from __future__ import annotations

from rcl_interfaces.msg import SetParametersResult
from rcl_interfaces.srv import SetParameters, SetParametersAtomically
from rclpy.parameter import Parameter

_TYPES = frozenset(t.value for t in Parameter.Type)


def refusal(node, parameter) -> str:
    """Why ``parameter`` (an rcl_interfaces/Parameter message) cannot be set on ``node``, or ''."""
    if parameter.value.type not in _TYPES:
        return f"parameter {parameter.name[:80]!r}: unknown type {parameter.value.type}"
    if not node.has_parameter(parameter.name):
        return f"parameter {parameter.name[:80]!r} is not declared"
    return ""


def guard_parameter_services(node):
    """Wrap the node's set_parameters and set_parameters_atomically callbacks."""
    for srv in node.services:
        if srv.srv_type is SetParameters:
            srv.callback = _one_by_one(node, srv.callback)
        elif srv.srv_type is SetParametersAtomically:
            srv.callback = _all_or_none(node, srv.callback)


def _one_by_one(node, callback):
    def guarded(request, response):
        for p in request.parameters:
            why = refusal(node, p)
            if why:
                response.results.append(SetParametersResult(successful=False, reason=why))
            else:
                response.results.extend(callback(SetParameters.Request(parameters=[p]),
                                                 SetParameters.Response()).results)
        return response
    return guarded


def _all_or_none(node, callback):
    def guarded(request, response):
        why = next((w for w in (refusal(node, p) for p in request.parameters) if w), "")
        if why:
            response.result = SetParametersResult(successful=False, reason=why)
            return response
        return callback(request, response)
    return guarded
