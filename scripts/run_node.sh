#!/usr/bin/env bash
# run_node.sh PKG EXE [ros args...]: `ros2 run` where a ROS installation provides it, else
# the executable where `ros2 run` would look (lib/PKG/EXE of the package's ament prefix: a
# sourced colcon install), else the same-named console script of the venv.
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: $0 PKG EXE [--ros-args ...]" >&2; exit 2; }
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
pkg=$1 exe=$2; shift 2
if command -v ros2 >/dev/null 2>&1; then
  exec ros2 run "$pkg" "$exe" "$@"
fi
path=$("$VENV/bin/python" -c 'import sys; from prompter_common.launch import node_executable; print(node_executable(*sys.argv[1:]))' "$pkg" "$exe") \
  || { echo "run_node: cannot look up $pkg $exe; run scripts/setup.sh" >&2; exit 2; }
[ -x "$path" ] || { echo "run_node: no executable $exe (package $pkg); run scripts/setup.sh" >&2; exit 2; }
exec "$path" "$@"
