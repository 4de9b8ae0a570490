"""language: serves ``language/parse`` (instruction -> task plan).

Modes: ``learned`` (default) parses the instruction text with the fine-tuned MiniLM parser
(``language/parser.py``); ``oracle`` returns the episode's ground-truth parse (the paper's
"+ gt lang."), read from the simulator's evaluate service, the one place ground truth may be read.
"""
from __future__ import annotations

import sys

from prompter_interfaces.msg import Subtask, TaskPlan
from prompter_interfaces.srv import EvaluateEpisode, ParseInstruction
from rclpy.callback_groups import ReentrantCallbackGroup

from prompter_common.ros.node_support import ConfigError, GraphNode, ServiceTimeout, call, declare, main_for, switch

from prompter_common.task_templates import Task, TemplateError, expand


def plan_message(task: Task, confidence: float = 1.0, error: str = "") -> TaskPlan:
    msg = TaskPlan(task_type=task.task_type, object_target=task.object_target,
                   parent_target=task.parent_target, mrecep_target=task.mrecep_target,
                   toggle_target=task.toggle_target, sliced=task.sliced,
                   confidence=float(confidence), error=error)
    msg.subtasks = [Subtask(object_class=o, action=a) for o, a in task.subtasks]
    return msg


class LanguageNode(GraphNode):
    def __init__(self, **node_kwargs):
        super().__init__("language", **node_kwargs)
        self.mode = switch(self, "language")
        self.timeout = declare(self, "service_timeout", 5.0, "Seconds to wait for a service answer.")
        weights = declare(self, "weights", "", "Learned parser weights file; empty = the shipped ones.")
        threads = declare(self, "threads", 1, "CPU threads of the learned parser (the other nodes need the rest).")
        self.parser = None
        if self.mode == "learned":
            from prompter_perception.language.model import ModelError
            from prompter_perception.language.parser import DEFAULT_WEIGHTS, LearnedParser
            try:
                self.parser = LearnedParser(weights or DEFAULT_WEIGHTS, threads=threads)
            except ModelError as e:
                raise ConfigError(str(e)) from None
        group = ReentrantCallbackGroup()
        self.evaluate = self.create_client(EvaluateEpisode, "sim/evaluate_episode", callback_group=group)
        self.create_service(ParseInstruction, "language/parse", self.on_parse, callback_group=group)
        self.get_logger().info(f"language parser up, mode {self.mode}")

    def on_parse(self, request, response):
        confidence = 1.0
        try:
            if self.parser is not None:
                parse = self.parser.parse(request.instruction)
                task, confidence = parse.task, parse.confidence
            else:
                task = self.parse_oracle(request.episode_id)
        except (ServiceTimeout, TemplateError, ValueError) as e:      # ParseError is a ValueError
            response.success, response.message = False, str(e)
            response.plan = TaskPlan(error=str(e))
            self.get_logger().warning(f"no plan for {request.instruction[:80]!r}: {e}")
            return response
        response.success = True
        response.message = f"{self.mode}: {len(task.subtasks)} subtasks, confidence {confidence:.2f}"
        response.plan = plan_message(task, confidence)
        self.get_logger().info(f"{request.instruction[:80]!r} -> {task.task_type}({task.object_target}, "
                               f"{task.parent_target or '-'}, {task.mrecep_target or '-'}, sliced={task.sliced}) "
                               f"confidence {confidence:.2f}")
        return response

    def parse_oracle(self, episode_id: str) -> Task:
        result = call(self.evaluate, EvaluateEpisode.Request(), self.timeout)
        if not result.success:
            raise ValueError(f"no ground truth: {result.message}")
        if episode_id and result.episode_id != episode_id:
            raise ValueError(f"episode {episode_id!r} asked, but the simulator has {result.episode_id!r} loaded")
        gt = result.ground_truth
        return expand(Task(gt.task_type, gt.object_target, gt.parent_target, gt.mrecep_target,
                           gt.toggle_target, gt.sliced))


def main(args=None):
    sys.exit(main_for(LanguageNode, args))
