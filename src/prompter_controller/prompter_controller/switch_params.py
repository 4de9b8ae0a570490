"""The policy's parameters from the run-level switches (prompter_common/switches.py), built the
same way by the controller node and the in-process runner: every controller switch that names a
PolicyParams field sets it, an on/off switch as a bool."""
from __future__ import annotations

from typing import Callable

from prompter_common.switches import SWITCHES

from .policy import PolicyParams

POLICY_SWITCHES = tuple(s.key for s in SWITCHES.values()
                        if s.node == "controller" and s.key in PolicyParams.__dataclass_fields__)


def policy_params(get: Callable[[str], object], **others) -> PolicyParams:
    """``get(key)``: the switch's value in this run; ``others``: PolicyParams that are no switch."""
    fields = {}
    for key in POLICY_SWITCHES:
        value = get(key)
        fields[key] = value == "on" if set(SWITCHES[key].choices) == {"on", "off"} else value
    return PolicyParams(**fields, **others)
