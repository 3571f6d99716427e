#!/usr/bin/env python3
"""An independent reference for the contact tests in this folder (rovers/tests/contact_*.hcc).

Wong-Reece driven rigid wheel in the Bekker form, written from the formulas of
docs/rovers/terramechanics.md (rover-facts 4.1) with nothing shared with the native
(stdlib/terramechanics.cc): composite Simpson on theta itself (no change of variable),
split at theta_m, and bisection for the sinkage under a load and for the slip that
balances a slope. Python's standard library only. Run it to print the values the .hcc
tests quote:

    python3 rovers/tests/wong_reece_reference.py
"""
import math

# Chrono Mars soil (demo_ROBOT_Curiosity_SCM.cpp) and the Chrono Curiosity wheel.
KC, KPHI, N, C, PHI, K = 1.4e3, 0.82e6, 1.0, 170.0, math.radians(35.0), 0.0178
C1, C2 = 0.43, 0.32
R, B = 0.25, 0.40
MASS, GRAVITY = 899.0, 3.71
INTERVALS = 4000  # per segment (even)


def forces(z, s):
    """(W, DP, T) at sinkage z (m) and slip s."""
    th1 = math.acos(1 - z / R)
    thm = (C1 + C2 * s) * th1
    k = KC / B + KPHI

    def sigma(th):
        if th >= thm:
            a = math.cos(th) - math.cos(th1)
        else:
            a = math.cos(th1 - th * (th1 - thm) / thm) - math.cos(th1)
        return k * (R * a) ** N if a > 0 else 0.0

    def tau(th):
        j = R * ((th1 - th) - (1 - s) * (math.sin(th1) - math.sin(th)))
        return (C + sigma(th) * math.tan(PHI)) * (1 - math.exp(-j / K))

    w = dp = t = 0.0
    for lo, hi in ((0.0, thm), (thm, th1)):
        h = (hi - lo) / INTERVALS
        for i in range(INTERVALS + 1):
            th = lo + i * h
            c = (1 if i in (0, INTERVALS) else (4 if i % 2 else 2)) * h / 3
            sg, ta = sigma(th), tau(th)
            w += c * R * B * (sg * math.cos(th) + ta * math.sin(th))
            dp += c * R * B * (ta * math.cos(th) - sg * math.sin(th))
            t += c * R * R * B * ta
    return w, dp, t


def bisect(f, lo, hi, steps=60):
    flo = f(lo)
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if (f(mid) < 0) == (flo < 0):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def sinkage(w, s):
    return bisect(lambda z: forces(z, s)[0] - w, 1e-6, 0.2)


def drawbar_at(w, s):
    return forces(sinkage(w, s), s)[1]


def balance_slip(w, slope, wheels=6):
    need = MASS * GRAVITY * math.sin(slope)
    return bisect(lambda s: wheels * drawbar_at(w, s) - need, 0.0, 0.6, 40)


def balance_slip_loads(loads, slope):
    """One slip for wheels of different loads."""
    need = MASS * GRAVITY * math.sin(slope)
    return bisect(lambda s: sum(drawbar_at(w, s) for w in loads) - need, 0.0, 0.6, 40)


if __name__ == "__main__":
    w = 555.9  # rover-facts 4.3: 899 kg x 3.71 m/s^2 / 6
    s15 = balance_slip(w, math.radians(15))
    print(f"15 deg, W = {w} N: slip {s15:.6f}, sinkage {sinkage(w, s15):.7f} m")
    s0 = balance_slip(w, 0.0)
    print(f"level, W = {w} N: slip {s0:.6f} (DP = 0), sinkage {sinkage(w, s0):.7f} m")
    avail = 6 * drawbar_at(w, 0.6)
    print(f"pull at slip 0.6: {avail:.4f} N; stall slope {math.degrees(math.asin(avail / (MASS * GRAVITY))):.6f} deg")
    loads = (700.0, 700.0, 500.0, 500.0, 400.0, 400.0)
    su = balance_slip_loads(loads, math.radians(8))
    print(f"8 deg, loads {loads}: slip {su:.6f}, sinkages "
          + " ".join(f"{sinkage(w, su):.7f}" for w in loads[::2]) + " m")
    wc = MASS * GRAVITY * math.cos(math.radians(15)) / 6
    print(f"statics 15 deg, W = {wc:.4f} N: pull at 0.6 {6 * drawbar_at(wc, 0.6):.4f} N, "
          f"resistance {MASS * GRAVITY * math.sin(math.radians(15)):.4f} N")
