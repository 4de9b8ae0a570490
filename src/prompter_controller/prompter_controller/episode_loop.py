"""The episode loop of the agent, once: observe, decide, act, feed the result back, until the
policy stops, the simulator ends the episode or the step budget is spent. The controller node
runs it over DDS (its observe waits for the frame and map topics, its act calls
sim/execute_action); the in-process runner runs it on the cores directly. ROS-free."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional, Tuple


@dataclass
class Outcome:
    steps: int
    reason: str
    finished: bool      # the policy ran its plan to the end (the simulator says whether the goal holds)


CANCELLED = "cancelled"
NOT_UNDERSTOOD = "instruction not understood"


def refusal(confidence: float, min_confidence: float) -> str:
    """Why a parse is too unsure to act on ('' when it is not): a robot asked in a language its
    parser never learned stops at once instead of carrying out a guess."""
    if confidence < min_confidence:
        return f"{NOT_UNDERSTOOD} (parse confidence {confidence:.2f} < min_confidence {min_confidence:g})"
    return ""


def run_policy(policy, observe: Callable[[], Tuple[object, object]],
               act: Callable[[object], Tuple[object, bool, str]], max_steps: int,
               before_act: Optional[Callable[[object, int], None]] = None,
               cancelled: Optional[Callable[[], bool]] = None) -> Outcome:
    """``observe()`` -> (Frame, MapView) of now; ``act(decision)`` -> (result code, whether the
    simulator ended the episode, its message); ``before_act(decision, step)`` reports a decision
    before it is carried out; ``cancelled()`` true stops the loop before the next action (the
    reason is CANCELLED)."""
    steps = 0
    while steps < max_steps:
        if cancelled is not None and cancelled():
            return Outcome(steps, CANCELLED, False)
        frame, view = observe()
        decision = policy.decide(frame, view)
        if decision is None or decision.action == "Stop":
            return Outcome(steps, policy.reason or (decision.message if decision else ""), policy.subtask is None)
        if cancelled is not None and cancelled():
            return Outcome(steps, CANCELLED, False)
        if before_act is not None:
            before_act(decision, steps)
        code, ended, message = act(decision)
        steps += 1
        policy.feedback(decision, code, frame, view)
        if ended:
            return Outcome(steps, f"the simulator ended the episode: {message or 'step or failure limit'}", False)
    return Outcome(steps, f"{max_steps} steps without finishing", False)
