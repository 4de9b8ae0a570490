"""``prompter-wait-nodes NAME... [--timeout S]``: wait until nodes are in the ROS graph.

Exits 0 once every name is discovered over DDS, 1 (naming the missing ones) after the timeout.
"""
from __future__ import annotations

import argparse
import sys
import time

import rclpy

from .domains import init_client


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="prompter-wait-nodes", description=__doc__)
    parser.add_argument("names", nargs="+")
    parser.add_argument("--timeout", type=float, default=60.0)
    args = parser.parse_args(argv)
    init_client(context=rclpy.get_default_context())
    node = rclpy.create_node("prompter_wait_nodes")
    missing = set(args.names)
    deadline = time.monotonic() + args.timeout
    try:
        while missing and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.2)
            missing -= set(node.get_node_names())
    except KeyboardInterrupt:
        return 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    if missing:
        print(f"not up after {args.timeout:.0f} s: {', '.join(sorted(missing))}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
