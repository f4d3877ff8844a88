#!/usr/bin/env python3
"""Compare the liquid moment Q_fluid(t) of several runs of one forced-roll case.

    scripts/compare_moment.py [--until T] [--smooth S] [--windows a,b,...] [--gci 8,10,12] LABEL=DIR ...

The runs are given coarse to fine; the last is the reference ("finest"). Every run is
cut to the time span all of them reached (or --until). Printed as Markdown:

- per run: max |Q| and its time, the extremes of Q (most negative, most positive) and
  their times, the time Q crosses zero (linear interpolation between samples; the
  phase of the liquid's response), the RMS of Q minus the finest's over the span
  relative to the finest's RMS, and the same after a running mean over --smooth
  seconds (the SPH moment carries acoustic noise at the sample rate);
- the mean of Q over each window of --windows;
- with `--gci` spacings (one per run, e.g. 8,10,12 particles across, read as 1/8,
  1/10, 1/12): for each scalar, the relative differences from the finest and the
  uncertainty of the finest value by the rules of `src/vv.rs` (`numerical_uncertainty`,
  formal order 1 as the project takes for the SPH): three levels, the observed order by
  the fixed-point iteration of Celik et al. (2008), eqs. (3)-(5), Roache's GCI with
  Fs = 1.25 when it lies within 10% of the formal order, else Fs = 3 with the order
  clipped to [0.5, 1]; oscillatory: half the range; no positive order: 3 x the largest
  difference (a bound); two levels: Fs = 3 with the formal order.
- `--reference LABEL` compares against that run instead of the last (2D against 3D).

Standard library only.
"""
import argparse
import csv
import math
import sys


def load(d):
    t, q, phi = [], [], []
    with open(f"{d}/timeseries.csv") as f:
        for r in csv.DictReader(f):
            t.append(float(r["t_s"]))
            q.append(float(r["q_fluid_nm"]))
            phi.append(float(r["phi_rad"]))
    return t, q, phi


def running_mean(t, q, width):
    if width <= 0:
        return q[:]
    out = []
    j0 = 0
    for i, ti in enumerate(t):
        lo, hi = ti - width / 2, ti + width / 2
        s = [q[k] for k in range(len(t)) if lo - 1e-12 <= t[k] <= hi + 1e-12]
        out.append(sum(s) / len(s))
    return out


def zero_crossings(t, q):
    z = []
    for i in range(1, len(t)):
        if q[i - 1] == 0.0:
            z.append(t[i - 1])
        elif q[i - 1] * q[i] < 0:
            z.append(t[i - 1] + (t[i] - t[i - 1]) * q[i - 1] / (q[i - 1] - q[i]))
    return z


def peak_fit(t, q, half, sign):
    """Time and value of the extreme (sign +1: largest, -1: smallest) of q by a least-squares
    parabola over +-half seconds around the sample extreme; None when the extreme lies
    within half of either end (the peak not reached)."""
    i = max(range(len(q)), key=lambda k: sign * q[k])
    if t[i] - t[0] < half or t[-1] - t[i] < half:
        return None
    pts = [(t[k] - t[i], q[k]) for k in range(len(t)) if abs(t[k] - t[i]) <= half + 1e-12]
    # normal equations for q = a + b x + c x^2
    S = [[sum(x ** (r + c) for x, _ in pts) for c in range(3)] for r in range(3)]
    B = [sum(y * x**r for x, y in pts) for r in range(3)]
    # Cramer's rule
    def det(m):
        return (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))
    d = det(S)
    co = []
    for j in range(3):
        m = [row[:] for row in S]
        for r in range(3):
            m[r][j] = B[r]
        co.append(det(m) / d)
    a, b, c = co
    x = -b / (2 * c)
    return t[i] + x, a + b * x + c * x * x


def observed_order(f1, f2, f3, r21, r32):
    e21, e32 = f2 - f1, f3 - f2
    if e21 == 0 or e32 == 0:
        return None
    s = math.copysign(1.0, e32 / e21)
    p = abs(math.log(abs(e32 / e21)) / math.log(r21))
    for _ in range(500):
        try:
            qv = math.log((r21**p - s) / (r32**p - s))
        except (ValueError, ZeroDivisionError, OverflowError):
            return None
        nxt = abs(math.log(abs(e32 / e21)) + qv) / math.log(r21)
        if not math.isfinite(nxt):
            return None
        if abs(nxt - p) < 1e-12:
            return nxt
        p = nxt
    return None


def gci_text(vals, hs, p_formal=1.0):
    """vals, hs coarse to fine; the uncertainty of the finest value by the rules of
    `src/vv.rs` (`numerical_uncertainty`, formal order 1 as for the SPH there)."""
    if len(vals) == 2:
        f2, f1 = vals
        r21 = hs[0] / hs[1]
        ext = (r21**p_formal * f1 - f2) / (r21**p_formal - 1)
        return f"two levels: GCI Fs = 3, order {p_formal:g}: {100 * 3 * abs(f1 - ext) / abs(f1):.2f}%"
    f3, f2, f1 = vals
    h3, h2, h1 = hs
    r21, r32 = h2 / h1, h3 / h2
    e21, e32 = f2 - f1, f3 - f2
    lo, hi = min(vals), max(vals)
    if e21 == 0 and e32 == 0:
        return "converged to the figures shown"
    if e21 == 0:
        return "the two finest agree"
    if e32 * e21 < 0:
        return f"oscillatory: no GCI; half the range {100 * (hi - lo) / 2 / abs(f1):.2f}%"
    shrink = abs(e32 / e21) > math.log(r32) / math.log(r21)
    p = observed_order(f1, f2, f3, r21, r32)
    if p is None or p <= 0 or not shrink:
        return f"no positive order: bound 3 x largest difference {100 * 3 * (hi - lo) / abs(f1):.2f}%"
    if abs(p - p_formal) / p_formal <= 0.1:
        pu, fs = p, 1.25
    else:
        pu, fs = min(max(p, 0.5), p_formal), 3.0
    ext = (r21**pu * f1 - f2) / (r21**pu - 1)
    return f"monotone, p = {p:.2f}; GCI (Fs {fs:g}, order {pu:.2f}) {100 * fs * abs(f1 - ext) / abs(f1):.2f}%, extrapolated {ext:.4f}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("runs", nargs="+", help="LABEL=DIR, coarse to fine")
    ap.add_argument("--until", type=float, default=None)
    ap.add_argument("--smooth", type=float, default=0.05)
    ap.add_argument("--peak-half", type=float, default=0.075, help="half width of the parabola fitted at the positive peak [s]")
    ap.add_argument("--windows", default="0,0.35,0.7,1.05,1.4")
    ap.add_argument("--gci", default=None, help="spacings, coarse to fine, e.g. 8,10,12 read as 1/8,1/10,1/12")
    ap.add_argument("--reference", default=None, help="LABEL of the run to compare against (default: the last)")
    a = ap.parse_args()
    runs = []
    for s in a.runs:
        lab, d = s.split("=", 1)
        runs.append((lab, *load(d)))
    tend = min(r[1][-1] for r in runs)
    if a.until is not None:
        tend = min(tend, a.until)
    cut = []
    for lab, t, q, phi in runs:
        n = sum(1 for x in t if x <= tend + 1e-9)
        cut.append((lab, t[:n], q[:n], phi[:n]))
    n = min(len(c[1]) for c in cut)
    cut = [(l, t[:n], q[:n], p[:n]) for l, t, q, p in cut]
    for l, t, _, _ in cut:
        assert all(abs(x - y) < 1e-9 for x, y in zip(t, cut[0][1])), f"{l}: sample times differ"
    ref = next(c for c in cut if c[0] == a.reference) if a.reference else cut[-1]
    rt, rq = ref[1], ref[2]
    rqs = running_mean(rt, rq, a.smooth)
    rms = lambda v: math.sqrt(sum(x * x for x in v) / len(v))
    print(f"span 0-{tend:g} s, {n} samples; reference {ref[0]}; smoothing {a.smooth:g} s running mean\n")
    print("| run | max abs(Q) (N m) at t | min Q at t | max Q at t | peak of smoothed Q (parabola): value at t | Q = 0 at t (smoothed) | RMS(Q - ref)/RMS(ref) | same, smoothed |")
    print("|---|---|---|---|---|---|---|---|")
    scal = {k: [] for k in ("max_abs", "min", "max", "zero", "t_min", "t_max")}
    for lab, t, q, _ in cut:
        qs = running_mean(t, q, a.smooth)
        i = max(range(n), key=lambda k: abs(q[k]))
        imin = min(range(n), key=lambda k: q[k])
        imax = max(range(n), key=lambda k: q[k])
        z = zero_crossings(t, qs)
        d = rms([x - y for x, y in zip(q, rq)]) / rms(rq)
        ds = rms([x - y for x, y in zip(qs, rqs)]) / rms(rqs)
        zt = ", ".join(f"{x:.4f}" for x in z) or "none"
        pk = peak_fit(t, qs, a.peak_half, 1)
        pkt = f"{pk[1]:.4f} at {pk[0]:.4f}" if pk else "not reached"
        scal.setdefault("peak", []).append(pk[1] if pk else float("nan"))
        scal.setdefault("t_peak", []).append(pk[0] if pk else float("nan"))
        print(f"| {lab} | {abs(q[i]):.4f} at {t[i]:.3f} | {q[imin]:.4f} at {t[imin]:.3f} | {q[imax]:.4f} at {t[imax]:.3f} | {pkt} | {zt} | {100 * d:.2f}% | {100 * ds:.2f}% |")
        scal["max_abs"].append(abs(q[i]))
        scal["min"].append(q[imin])
        scal["max"].append(q[imax])
        scal["t_min"].append(t[imin])
        scal["t_max"].append(t[imax])
        scal["zero"].append(z[0] if z else float("nan"))
    w = [float(x) for x in a.windows.split(",")]
    w = [x for x in w if x <= tend + 1e-9]
    if len(w) >= 2:
        print("\nmean Q (N m) over each window:\n")
        print("| run | " + " | ".join(f"{w[k]:g}-{w[k + 1]:g} s" for k in range(len(w) - 1)) + " |")
        print("|---|" + "---|" * (len(w) - 1))
        means = []
        for lab, t, q, _ in cut:
            m = []
            for k in range(len(w) - 1):
                s = [q[j] for j in range(n) if w[k] - 1e-9 <= t[j] <= w[k + 1] + 1e-9]
                m.append(sum(s) / len(s))
            means.append(m)
            print(f"| {lab} | " + " | ".join(f"{x:.4f}" for x in m) + " |")
        for k in range(len(w) - 1):
            scal[f"mean {w[k]:g}-{w[k + 1]:g}"] = [m[k] for m in means]
    if a.gci:
        hs = [1.0 / float(x) for x in a.gci.split(",")]
        assert len(hs) == len(cut)
        print("\nconvergence (coarse to fine; relative to the finest):\n")
        print("| quantity | values | differences | verdict |")
        print("|---|---|---|---|")
        for k, v in scal.items():
            if any(not math.isfinite(x) for x in v):
                continue
            diffs = ", ".join(f"{100 * (v[j] - v[-1]) / abs(v[-1]):+.2f}%" for j in range(len(v) - 1)) if not k.startswith("t_") and k != "zero" else ", ".join(f"{v[j] - v[-1]:+.4f} s" for j in range(len(v) - 1))
            timing = k.startswith("t_") or k == "zero"
            verdict = "(a time: differences only)" if timing else gci_text(v, hs)
            print(f"| {k} | " + ", ".join(f"{x:.4f}" for x in v) + f" | {diffs} | {verdict} |")


if __name__ == "__main__":
    sys.exit(main())
