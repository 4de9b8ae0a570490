#!/usr/bin/env bash
# run_graph.sh [--profile NAME|FILE] [--params FILE] [--until-up] [--timeout S]
# Starts every node of the graph, waits until each is up, and supervises them: on Ctrl-C, or
# when any node dies, it stops the others (by their pids) and exits non-zero, naming the node.
# --until-up: stop cleanly (exit 0) once all nodes are up; a smoke test of the whole graph.
set -uo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"

profile=alfred_agent params="$ROOT/config/default.yaml" until_up=0 timeout=60
while [ $# -gt 0 ]; do
  case $1 in
    --profile) profile=$2; shift 2 ;;
    --params) params=$2; shift 2 ;;
    --until-up) until_up=1; shift ;;
    --timeout) timeout=$2; shift 2 ;;
    -h|--help) sed -n '2,5p' "$0"; exit 0 ;;
    *) echo "run_graph: unknown argument $1" >&2; exit 2 ;;
  esac
done
[ -f "$params" ] || { echo "run_graph: no parameter file $params" >&2; exit 2; }
# modules, not console scripts: under a sourced colcon install these are the install's
PY="$VENV/bin/python"
"$PY" -m prompter_common.profile_check "$profile" >/dev/null || exit 2

# "PKG EXE" of every node, as prompter_common/launch.py lists them (the one list of the graph)
mapfile -t NODES < <("$PY" -c "from prompter_common.launch import NODES; print(*(f'{p} {e}' for p, e in NODES), sep='\n')")
[ ${#NODES[@]} -gt 0 ] || { echo "run_graph: no node list (run scripts/setup.sh)" >&2; exit 2; }
declare -A PIDS=()

stop_all() {
  # SIGTERM: a non-interactive shell starts background jobs with SIGINT ignored, and rclpy
  # shuts down as cleanly on SIGTERM
  [ -n "${waiter:-}" ] && kill "$waiter" 2>/dev/null
  for name in "${!PIDS[@]}"; do kill -TERM "${PIDS[$name]}" 2>/dev/null; done
  for _ in $(seq 100); do  # up to 10 s for a clean shutdown (a loaded machine is slow), then force
    alive=0; for pid in "${PIDS[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [ $alive = 0 ] && return; sleep 0.1
  done
  for name in "${!PIDS[@]}"; do
    if kill -0 "${PIDS[$name]}" 2>/dev/null; then
      echo "[graph] $name did not stop within 10 s; killing it" >&2
      kill -KILL "${PIDS[$name]}" 2>/dev/null
    fi
  done
}
trap 'echo "[graph] interrupted, stopping nodes"; stop_all; exit 130' INT TERM

for entry in "${NODES[@]}"; do
  read -r pkg exe <<<"$entry"
  # own session: a terminal's Ctrl-C reaches this script only, which then stops each node
  setsid "$ROOT/scripts/run_node.sh" "$pkg" "$exe" --ros-args --params-file "$params" -p "profile:=$profile" &
  PIDS[$exe]=$!
done

# a sleep that a trapped signal interrupts at once (the wait builtin returns for the trap)
nap() { sleep 0.2 & wait $!; }

dead_node() {  # prints the name of a node whose process has exited, if any
  for name in "${!PIDS[@]}"; do kill -0 "${PIDS[$name]}" 2>/dev/null || { echo "$name"; return; }; done
}

# up = every node's name is in the ROS graph (asked over DDS, as any client would see it)
"$PY" -m prompter_common.ros.wait_nodes --timeout "$timeout" "${!PIDS[@]}" &
waiter=$!
while kill -0 $waiter 2>/dev/null; do
  dead=$(dead_node); [ -n "$dead" ] && break; nap
done
if [ -n "${dead:-}" ]; then
  kill $waiter 2>/dev/null; wait "${PIDS[$dead]}"; rc=$?
  echo "[graph] node $dead died while starting (exit $rc); stopping the others" >&2
  stop_all; exit 1
fi
wait $waiter || { echo "[graph] not all nodes came up within ${timeout}s; stopping" >&2; stop_all; exit 1; }
echo "[graph] all ${#PIDS[@]} nodes up: ${!PIDS[*]} (profile $profile)"
echo "[graph] pids:$(for n in "${!PIDS[@]}"; do printf ' %s=%s' "$n" "${PIDS[$n]}"; done)"

if [ $until_up = 1 ]; then
  stop_all; echo "[graph] stopped cleanly"; exit 0
fi
while true; do
  nap
  dead=$(dead_node)
  if [ -n "$dead" ]; then
    wait "${PIDS[$dead]}"; rc=$?
    echo "[graph] node $dead died (exit $rc); stopping the others" >&2
    unset "PIDS[$dead]"; stop_all; exit 1
  fi
done
