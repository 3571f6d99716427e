#!/usr/bin/env bash
# Writes parabola.asc: an ESRI ASCII grid of the parabolic trough z = c x^2 with c = 0.05
# (1/m), nodes every 0.25 m over x in [-10, 10], y in [-2, 2] (81 x 17 nodes, cell
# centres on the nodes: xllcenter/yllcenter). Used by examples/marsokhod/parabola_dem.hcc
# and examples/rocker_bogie/trough_dem.hcc.
# Heights are printed with 17 significant digits, so the file holds the doubles of
# c x^2 at the nodes (x = -10 + 0.25 i is exact in binary).
# Usage: examples/data/make_parabola.sh > examples/data/parabola.asc
set -euo pipefail
awk 'BEGIN {
  c = 0.05; nx = 81; ny = 17; h = 0.25; x0 = -10; y0 = -2
  printf "ncols %d\nnrows %d\nxllcenter %g\nyllcenter %g\ncellsize %g\n", nx, ny, x0, y0, h
  for (r = 0; r < ny; r++) {            # rows run north to south; z does not depend on y
    line = ""
    for (i = 0; i < nx; i++) {
      x = x0 + h * i
      line = line (i ? " " : "") sprintf("%.17g", c * x * x)
    }
    print line
  }
}'
