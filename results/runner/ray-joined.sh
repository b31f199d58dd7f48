#!/bin/bash
cd /tmp/ab
export PYTHONPATH=/tmp/ab/new
/tmp/venv-plain/bin/ray start --head --num-cpus 2 --include-dashboard false --port 6390 --disable-usage-stats > /tmp/ab/raystart.log 2>&1 || { echo "ray start failed"; tail -5 /tmp/ab/raystart.log; exit 1; }
sleep 3
run() { # executor tag extra...
  rm -rf /tmp/ab/out-j-$2
  local t0=$(date +%s.%N)
  local line=$(/tmp/venv-plain/bin/python -m mintet.cli.main run /tmp/ab/medium.toml --out /tmp/ab/out-j-$2 --executor $1 --workers 2 "${@:3}" 2>&1 | tail -1)
  local t1=$(date +%s.%N)
  printf "%s %-5s wall %6.1f s  load %s | %s\n" "$2" "$1" "$(echo "$t1 - $t0" | bc)" "$(cut -d' ' -f1 /proc/loadavg)" "$line"
}
echo "start $(date) load $(cat /proc/loadavg)"
for i in 1 2 3; do run local L$i; run ray J$i --address 127.0.0.1:6390; done
echo "end $(date) load $(cat /proc/loadavg)"
/tmp/venv-plain/bin/ray stop > /dev/null 2>&1
