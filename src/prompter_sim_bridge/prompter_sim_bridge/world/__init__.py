"""The ROS-free simulated household: scene description, pybullet builder, World, scene sources.

Never imports rclpy: the sim_bridge node wraps this core (docs/design.md §2).
"""
from .scene import AgentStart, Episode, Receptacle, Room, Scene, SceneObject, Wall
from .world import ACTIONS, NAVIGATION_ACTIONS, Observation, StepResult, World

__all__ = ["ACTIONS", "NAVIGATION_ACTIONS", "AgentStart", "Episode", "Observation", "Receptacle", "Room",
           "Scene", "SceneObject", "StepResult", "Wall", "World"]
