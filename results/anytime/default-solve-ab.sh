#!/bin/bash
# default-solve-ab.sh OLD NEW SPEC...: mintet solve's default search (no budget, no proof) on each
# SPEC (sphere:N:SEED or prism:N:0, N points), from tree copy OLD and then NEW, one process each;
# prints each run's (internal edges, seconds, what ran, max-degree pulling) and the load.
old=$1 new=$2; shift 2
here=$(cd "$(dirname "$0")" && pwd)
echo "# start $(date -u) load $(cut -d' ' -f1-3 /proc/loadavg)"
for spec in "$@"; do
  for tree in "$old" "$new"; do
    r=$(PYTHONPATH=$tree python "$here/default_solve.py" "$spec" 2>/dev/null)
    echo "$spec $(basename "$tree") $r load $(cut -d' ' -f1 /proc/loadavg)"
  done
done
echo "# end $(date -u) load $(cut -d' ' -f1-3 /proc/loadavg)"
