#!/usr/bin/env bash
# The fault drill (issue 32): 20 procedural room episodes on 2 graphs, a random node of a
# random graph SIGKILLed every 20-40 s; then every episode must be in episodes.jsonl exactly
# once, each killed one a run error naming its node, and --resume --retry-errors must finish
# them. Ends with "drill: N kills, M episodes, all accounted for". About 10 minutes on 2 cores.
# Extra arguments go to prompter-fault-drill (e.g. --seed 1 --out /tmp/drill).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bash "$ROOT/scripts/setup.sh"
source "$ROOT/scripts/env.sh"
exec "$VENV/bin/python" -m prompter_eval.fault_drill "$@"
