#!/bin/bash
# In-process and a private Ray of 2 workers in turn, each under cpuacct.py (CPU seconds by process and
# thread):  rayacct.sh TREE SUITE.toml ROUNDS
# Run it from outside the repository: `python -m` puts the working folder first on sys.path.
tree=$1; suite=$2; rounds=$3; here=$(cd "$(dirname "$0")" && pwd)
export PYTHONPATH=$tree
echo "# rayacct.sh $tree $suite $rounds; start $(date) load $(cat /proc/loadavg)"
for i in $(seq 1 "$rounds"); do
  for ex in local ray; do
    out=/tmp/ab/outacct-$ex$i; rm -rf "$out"
    echo "## $ex round $i, load $(cut -d' ' -f1 /proc/loadavg)"
    /tmp/venv-plain/bin/python "$here/cpuacct.py" /tmp/venv-plain/bin/python -m mintet.cli.main run "$suite" \
      --out "$out" --executor $ex --workers 2 2>&1 | grep -v "^\s*$" | grep -v "\[#*-*\]" | tail -12
  done
done
echo "# end $(date) load $(cat /proc/loadavg)"
