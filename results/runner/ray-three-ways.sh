#!/bin/bash
# `mintet run` on one suite in-process, on a private Ray and joined to a running one, in turn, from one tree:
#   ray-three-ways.sh TREE SUITE.toml ROUNDS [PORT]
# TREE: a copy of the repository with its compiled mintet/_core*.so (as in ray-private-ab.sh); the
# running Ray (`ray start --head --num-cpus 2`, its workers given PYTHONPATH=TREE) is up for the whole
# script, idle during the other runs, so every run sees the same machine.  wall = the whole command.
tree=$1; suite=$2; rounds=$3; port=${4:-6390}
export PYTHONPATH=$tree
py=/tmp/venv-plain/bin/python
/tmp/venv-plain/bin/ray start --head --num-cpus 2 --include-dashboard false --port "$port" --disable-usage-stats > /tmp/ab/raystart.log 2>&1 \
  || { echo "ray start failed"; tail -5 /tmp/ab/raystart.log; exit 1; }
sleep 3
run() { # tag executor extra...
  local out=/tmp/ab/out3-$1
  rm -rf "$out"
  local t0=$(date +%s.%N)
  local line=$($py -m mintet.cli.main run "$suite" --out "$out" --executor $2 --workers 2 "${@:3}" 2>&1 | tail -1)
  local t1=$(date +%s.%N)
  printf "%-3s %-5s wall %6.2f s  load %s | %s\n" "$1" "$2" "$(echo "$t1 - $t0" | bc)" "$(cut -d' ' -f1 /proc/loadavg)" "$line"
}
echo "start $(date) load $(cat /proc/loadavg)"
for i in $(seq 1 "$rounds"); do
  run L$i local; run P$i ray; run J$i ray --address 127.0.0.1:$port
done
echo "end $(date) load $(cat /proc/loadavg)"
/tmp/venv-plain/bin/ray stop > /dev/null 2>&1
