#!/bin/sh
# Writes fleet_N.hcc: N patrolling Marsokhods (patrol.hcc) on one seeded bicubic crater
# field, in rows of ten, 12 m apart (each patrol stays within about 5 m of its start).
# usage: bench/models/fleet/gen_fleet.sh N > bench/models/fleet/fleet_N.hcc
set -eu
n=${1:?usage: gen_fleet.sh N}
rows=$(( (n + 9) / 10 ))
size=$(( 12 * (rows > 1 ? (rows > 10 ? rows : 10) : 10) + 12 ))
echo "// $n patrolling Marsokhods (patrol.hcc) on one bicubic crater field, 12 m apart."
echo "// Written by gen_fleet.sh $n; the fleet benchmark (bench/fleet) runs it."
echo 'import "patrol.hcc";'
echo "GeneratedTerrain g(seed = 7, size = $size, cell = 0.5, craters = $(( n / 2 + 5 )), rocks = $(( 4 * n + 20 )));"
i=0
while [ "$i" -lt "$n" ]; do
  x=$(( 12 * (i % 10) + 8 ))
  y=$(( 12 * (i / 10) + 8 ))
  echo "Patrol P$i(x0 = $x, y0 = $y, phi0 = 0.$(( i % 7 )), terrain = g);"
  i=$((i + 1))
done
