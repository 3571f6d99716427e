#!/usr/bin/env bash
# Writes bumps.asc: an ESRI ASCII grid of rolling, bumpy ground with a crater, 0.5 m
# cells (61 x 61 nodes over x, y in [0, 30] m, cell centres on the nodes), heights
#   z = 0.25 sin(2 pi x / 7) sin(2 pi y / 5) + 0.08 sin(2 pi (x + 2 y) / 2.3)
#       - 0.6 exp(-((x - 17)^2 + (y - 12)^2) / 4.5) + 0.02 x
# (m): a field a rover must cross with pitch and roll changing at every wheel turn.
# Used by rovers/tests/route_dem*.hcc. Heights with 17 significant digits.
# Usage: examples/data/make_bumps.sh > examples/data/bumps.asc
set -euo pipefail
awk 'BEGIN {
  pi = 3.14159265358979323846; nx = 61; ny = 61; h = 0.5; x0 = 0; y0 = 0
  printf "ncols %d\nnrows %d\nxllcenter %g\nyllcenter %g\ncellsize %g\n", nx, ny, x0, y0, h
  for (r = ny - 1; r >= 0; r--) {       # rows run north to south
    y = y0 + h * r
    line = ""
    for (i = 0; i < nx; i++) {
      x = x0 + h * i
      z = 0.25 * sin(2 * pi * x / 7) * sin(2 * pi * y / 5) + 0.08 * sin(2 * pi * (x + 2 * y) / 2.3) \
          - 0.6 * exp(-((x - 17) ^ 2 + (y - 12) ^ 2) / 4.5) + 0.02 * x
      line = line (i ? " " : "") sprintf("%.17g", z)
    }
    print line
  }
}'
