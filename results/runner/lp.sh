#!/bin/bash
# in-process and a private Ray of 2 workers, alternating, from one tree: lp.sh TREE SUITE ROUNDS
tree=$1; suite=$2; rounds=$3
export PYTHONPATH=$tree
run() {
  local out=/tmp/ab/outlp-$1; rm -rf "$out"
  local t0=$(date +%s.%N)
  local line=$(/tmp/venv-plain/bin/python -m mintet.cli.main run "$suite" --out "$out" --executor $2 --workers 2 2>&1 | tail -1)
  local t1=$(date +%s.%N)
  printf "%-3s %-5s wall %6.2f s  load %s | %s\n" "$1" "$2" "$(echo "$t1 - $t0" | bc)" "$(cut -d' ' -f1 /proc/loadavg)" "$line"
}
echo "# lp.sh $tree $suite $rounds; start $(date) load $(cat /proc/loadavg)"
for i in $(seq 1 "$rounds"); do run L$i local; run P$i ray; done
echo "# end $(date) load $(cat /proc/loadavg)"
