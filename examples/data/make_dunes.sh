#!/usr/bin/env bash
# Writes dunes.asc: an ESRI ASCII grid of gentle rolling ground with a shallow crater and
# a small rise to the east, 0.5 m cells (41 x 41 nodes over x, y in [0, 20] m, cell centres
# on the nodes), heights
#   z = 0.3 sin(2 pi x / 14) cos(2 pi y / 18) - 0.3 exp(-((x - 12)^2 + (y - 9)^2) / 8)
#       + 0.04 x
# (m): slopes up to about 0.2 (11 deg), which a Curiosity-class rover climbs on the Chrono
# Mars soil with slips up to about 0.4 (it stalls near 14 deg). Used by
# examples/rocker_bogie/route_soil.hcc. Heights with 17 significant digits.
# Usage: examples/data/make_dunes.sh > examples/data/dunes.asc
set -euo pipefail
awk 'BEGIN {
  pi = 3.14159265358979323846; nx = 41; ny = 41; h = 0.5; x0 = 0; y0 = 0
  printf "ncols %d\nnrows %d\nxllcenter %g\nyllcenter %g\ncellsize %g\n", nx, ny, x0, y0, h
  for (r = ny - 1; r >= 0; r--) {       # rows run north to south
    y = y0 + h * r
    line = ""
    for (i = 0; i < nx; i++) {
      x = x0 + h * i
      z = 0.3 * sin(2 * pi * x / 14) * cos(2 * pi * y / 18) \
          - 0.3 * exp(-((x - 12) ^ 2 + (y - 9) ^ 2) / 8) + 0.04 * x
      line = line (i ? " " : "") sprintf("%.17g", z)
    }
    print line
  }
}'
