#!/bin/bash
# In turn: `mintet run` in-process (L), two in-process runs of the same suite at once (C: what two cores
# can give at all), and on a private Ray of 2 workers (P), from one tree copy:
#   ceiling-rounds.sh TREE SUITE.toml ROUNDS
# ceiling = C's wall / (2 x L's wall); private = P's wall / L's wall.  wall = the whole command(s).
tree=$1; suite=$2; rounds=$3
export PYTHONPATH=$tree
py=/tmp/venv-plain/bin/python
one() { rm -rf "$1"; $py -m mintet.cli.main run "$suite" --out "$1" --executor "$2" --workers 2 > /dev/null 2>&1; }
now() { date +%s.%N; }
echo "start $(date) load $(cat /proc/loadavg)"
for i in $(seq 1 "$rounds"); do
  t0=$(now); one /tmp/ab/ceil-L local; t1=$(now)
  one /tmp/ab/ceil-C1 local & one /tmp/ab/ceil-C2 local & wait; t2=$(now)
  one /tmp/ab/ceil-P ray; t3=$(now)
  L=$(echo "$t1 - $t0" | bc); C=$(echo "$t2 - $t1" | bc); P=$(echo "$t3 - $t2" | bc)
  printf "round %d  L %6.2f s  C %6.2f s  P %6.2f s  ceiling %.3f  private %.3f  load %s\n" "$i" "$L" "$C" "$P" \
    "$(echo "$C / (2 * $L)" | bc -l)" "$(echo "$P / $L" | bc -l)" "$(cut -d' ' -f1 /proc/loadavg)"
done
echo "end $(date) load $(cat /proc/loadavg)"
