#!/usr/bin/env python3
"""An independent reference for rovers/tests/rocker_bogie_statics_*.hcc and
contact_curiosity_climb_{15,12}deg.hcc.

The quasi-static normal loads of a rocker-bogie rover standing on a plane of slope `a`
along its heading (roll 0, the linkage in its nominal shape), from the six equilibrium
equations written directly and solved by Gaussian elimination (not the closed-form chain
of rovers/rocker_bogie_statics.hcc):

  each bogie:        sum over its two wheels of N_i e_i(B) = 0
  the differential:  sum over the left wheels of N_i e_i(A) = the same over the right ones
  whole rover pitch: sum of N_i e_i(G) = 0
  whole rover roll:  sum of N_i y_i = 0
  normal force:      sum of N_i = m g cos a
with e_i(P) = (x_i - P_x) + mu (P_z - z_c) the lever arm about a point P of wheel i's
normal load N_i and of its traction mu N_i (mu = tan a: every wheel pulls the same
fraction of its load), z_c the contact line (hub height - wheel radius).

Then, for the Curiosity climb, the Wong-Reece slip and sinkages at those loads from
wong_reece_reference.py. Python's standard library only:

    python3 rovers/tests/rocker_bogie_statics_reference.py
"""
import math
import wong_reece_reference as wr


def solve(a, b):
    n = len(b)
    m = [row[:] + [b[i]] for i, row in enumerate(a)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(m[r][c]))
        m[c], m[p] = m[p], m[c]
        for r in range(n):
            if r != c:
                f = m[r][c] / m[c][c]
                m[r] = [x - f * y for x, y in zip(m[r], m[c])]
    return [m[i][n] / m[i][i] for i in range(n)]


def loads(geo, mass, g, slope):
    """Loads (FL, FR, ML, MR, RL, RR) in N; geo in the chassis frame. The bogie carries the
    middle and rear wheels, or with geo["bogie_at_front"] the front and middle ones."""
    xf, xm, xr, hub, r = geo["front_x"], geo["middle_x"], geo["rear_x"], geo["hub_z"], geo["r"]
    yf, ym = geo["track"] / 2, geo["track_middle"] / 2
    ax, az, bx, bz, gx, gz = geo["ax"], geo["az"], geo["bx"], geo["bz"], geo["gx"], geo["gz"]
    zc = hub - r
    mu = math.tan(slope)
    xs = [xf, xf, xm, xm, xr, xr]
    ys = [yf, -yf, ym, -ym, yf, -yf]

    def e(i, px, pz):
        return (xs[i] - px) + mu * (pz - zc)

    left, right = [0, 2, 4], [1, 3, 5]
    bogie_l, bogie_r = ((0, 2), (1, 3)) if geo.get("bogie_at_front") else ((2, 4), (3, 5))
    rows = [
        [e(i, bx, bz) if i in bogie_l else 0.0 for i in range(6)],
        [e(i, bx, bz) if i in bogie_r else 0.0 for i in range(6)],
        [e(i, ax, az) * (1 if i in left else -1) for i in range(6)],
        [e(i, gx, gz) for i in range(6)],
        ys,
        [1.0] * 6,
    ]
    return solve(rows, [0, 0, 0, 0, 0, mass * g * math.cos(slope)])


ROCKY7 = dict(front_x=0.40875, middle_x=0.12075 - 0.16 * math.sin(math.radians(49)) + 0.069,
              rear_x=0.12075 - 0.16 * math.sin(math.radians(49)) - 0.069, hub_z=-0.02,
              r=0.065, track=0.4, track_middle=0.4, ax=0.12075, az=0.105,
              bx=0.12075 - 0.16 * math.sin(math.radians(49)), bz=0.0)
# Sojourner as rovers/sojourner.hcc assumes it: the bogie at the front (its pivot midway
# between the front and middle hubs, 0.065 m above them), the rocker pivot the chassis
# reference, hubs 0.095 m below it.
SOJOURNER = dict(front_x=0.25, middle_x=0.0, rear_x=-0.25, hub_z=-0.095, r=0.065,
                 track=0.41, track_middle=0.41, ax=0.0, az=0.0, bx=0.125, bz=-0.03,
                 bogie_at_front=True)
CURIOSITY = dict(front_x=1.095, middle_x=-0.089, rear_x=-1.163, hub_z=0.249, r=0.25,
                 track=2.126, track_middle=2.388, ax=0.214, az=0.8754, bx=-0.54, bz=0.6433)

if __name__ == "__main__":
    fmt = lambda v: " ".join(f"{x:.6f}" for x in v)
    r7 = dict(ROCKY7, gx=0.05, gz=0.1)
    print("Rocky 7, 14 kg, g 9.81, CoM (0.05, 0.1), level:", fmt(loads(r7, 14.0, 9.81, 0.0)))
    print("Rocky 7, slope 10 deg:", fmt(loads(r7, 14.0, 9.81, math.radians(10))))
    so = dict(SOJOURNER, gx=0.03, gz=0.05)
    print("Sojourner, 11.5 kg, g 3.71, CoM (0.03, 0.05), level:", fmt(loads(so, 11.5, 3.71, 0.0)))
    print("Sojourner, slope 10 deg:", fmt(loads(so, 11.5, 3.71, math.radians(10))))
    cu = dict(CURIOSITY, gx=0.0, gz=0.8754)
    level = loads(cu, 830.86, 3.71, 0.0)
    print("Curiosity, 830.86 kg, g 3.71, CoM (0, 0.8754), level:", fmt(level))
    wr.MASS = 830.86
    s0 = wr.balance_slip_loads(level, 0.0)
    print(f"  level: slip {s0:.7f} (the pulls sum to 0), sinkages FL ML RL "
          + " ".join(f"{wr.sinkage(x, s0):.7f}" for x in level[::2]))
    for deg in (15.0, 12.0):
        w = loads(cu, 830.86, 3.71, math.radians(deg))
        print(f"Curiosity slope {deg} deg:", fmt(w))
        wr.MASS = 830.86
        need = 830.86 * 3.71 * math.sin(math.radians(deg))
        avail = sum(wr.drawbar_at(x, 0.6) for x in w)
        print(f"  pull at slip 0.6 {avail:.4f} N, resistance {need:.4f} N")
        if avail >= need:
            s = wr.balance_slip_loads(w, math.radians(deg))
            print(f"  slip {s:.6f}, sinkages FL ML RL " + " ".join(f"{wr.sinkage(x, s):.7f}" for x in w[::2]))
