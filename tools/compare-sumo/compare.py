#!/usr/bin/env python3
"""Compare SUMO's FCD trajectories of the IDM platoon with stopgo's trajectory CSV.

    python3 compare.py --case DIR/case.json --sumo-fcd FCD.xml [--stopgo-csv RUN.csv]
                       [--first 5] [--json OUT.json]

Both sides are brought onto one grid: step n = round(t / dt), vehicle i (0 = leader, then the
followers front to back; SUMO's ids are the same numbers), positions relative to the leader's
position at t = 0 (SUMO's are along the lane, stopgo's are its own x), gaps recomputed from the
positions as x_{i-1} - x_i - length. Reported: max |dv|, max |dgap| and max |dx| over every
vehicle and step, and per vehicle for the first few.

The two programs use different position updates (README): SUMO's ballistic or semi-implicit
rule (case.json says which) against stopgo's explicit Euler. To tell that apart from a real
disagreement, the case is also computed here in plain Python under both rules (replica.py),
and the report has four parts:

  1. SUMO   vs replica(SUMO rule)   - must agree to SUMO's output precision: SUMO runs the IDM
                                      configured here, one internal step per step.
  2. stopgo vs replica(Euler)       - must agree to rounding: stopgo runs the same IDM.
  3. replica(SUMO rule) vs replica(Euler) - the effect of the update rule alone (O(dt)).
  4. SUMO   vs stopgo               - the headline; given 1 and 2 it must equal 3.

Exit status 0 when every check that could run passed, 1 when one failed, 2 on bad input.
Standard library only.
"""

import argparse
import csv
import json
import math
import os
import sys
import xml.etree.ElementTree as ET
from array import array

import replica

# Tolerances of the checks, from the precision of the data, not from the results: SUMO's FCD is
# written with 8 decimals by bench.py (rounding 5e-9), and the rounding differences between
# C++ and Python arithmetic stay far below that over a few thousand steps; 1e-6 leaves room
# for a run written with --precision 6.
REPLICA_TOL_MPS = 1e-6
REPLICA_TOL_M = 1e-5


class InputError(Exception):
    """The input files do not describe the case (missing steps, vehicles, columns)."""


def grid_index(case, t_s):
    n = round(t_s / case["dt_s"])
    if abs(n * case["dt_s"] - t_s) > 1e-6 or not 0 <= n <= case["steps"]:
        raise InputError("time %r is not on the grid 0, dt, .., duration" % t_s)
    return n


def empty_grid(case):
    size = (case["steps"] + 1) * (case["vehicles"] + 1)
    return array("d", [math.nan]) * size


def check_complete(name, xs, vs):
    missing = sum(1 for k in range(len(xs)) if math.isnan(xs[k]) or math.isnan(vs[k]))
    if missing:
        raise InputError("%s: %d (step, vehicle) entries are missing" % (name, missing))


def read_fcd(path, case):
    """SUMO FCD XML, streamed: positions relative to the leader's start, speeds."""
    count = case["vehicles"] + 1
    xs, vs = empty_grid(case), empty_grid(case)
    origin = case["leader_start_m"]
    try:
        for _, el in ET.iterparse(path, events=("end",)):
            if el.tag != "timestep":
                continue
            n = grid_index(case, float(el.get("time")))
            for veh in el.iter("vehicle"):
                i = int(veh.get("id"))
                if not 0 <= i < count:
                    raise InputError("%s: unexpected vehicle id %s" % (path, veh.get("id")))
                if veh.get("lane", case["lane_id"]) != case["lane_id"]:
                    raise InputError("%s: vehicle %d left lane %s" % (path, i, case["lane_id"]))
                xs[n * count + i] = float(veh.get("pos")) - origin
                vs[n * count + i] = float(veh.get("speed"))
            el.clear()
    except (ET.ParseError, TypeError, ValueError) as e:
        raise InputError("%s: %s" % (path, e)) from e
    check_complete(path, xs, vs)
    return xs, vs


def read_stopgo_csv(path, case):
    """stopgo trajectory CSV (docs/format.md §5): positions relative to its leader's start."""
    count = case["vehicles"] + 1
    xs, vs = empty_grid(case), empty_grid(case)
    with open(path, newline="", encoding="UTF-8") as f:
        rows = csv.reader(f)
        header = next(rows, None)
        want = ["t", "vehicle", "kind", "x", "v", "a", "spacing", "gap"]
        if header is None or header[: len(want)] != want:
            raise InputError("%s: header %r, expected %s" % (path, header, ",".join(want)))
        try:
            for line, row in enumerate(rows, start=2):
                n = grid_index(case, float(row[0]))
                i = int(row[1])
                if not 0 <= i < count:
                    raise InputError("%s:%d: unexpected vehicle %d" % (path, line, i))
                if (i == 0) != (row[2] == "leader"):
                    raise InputError("%s:%d: vehicle %d has kind %s" % (path, line, i, row[2]))
                xs[n * count + i] = float(row[3])
                vs[n * count + i] = float(row[4])
        except (IndexError, ValueError) as e:
            raise InputError("%s: %s" % (path, e)) from e
    check_complete(path, xs, vs)
    origin = xs[0]
    for k in range(len(xs)):
        xs[k] -= origin
    return xs, vs


def differences(case, a, b, first):
    """Largest |dv|, |dgap|, |dx| between two runs, overall and for vehicles 0..first."""
    (xa, va), (xb, vb) = a, b
    count, dt, length = case["vehicles"] + 1, case["dt_s"], case["length_m"]
    worst = {"v": (0.0, 0, 0), "gap": (0.0, 0, 0), "x": (0.0, 0, 0)}
    per = [{"vehicle": i, "v": 0.0, "gap": 0.0, "x": 0.0} for i in range(min(first, count - 1) + 1)]
    for n in range(case["steps"] + 1):
        base = n * count
        for i in range(count):
            k = base + i
            d = {"v": abs(va[k] - vb[k]), "x": abs(xa[k] - xb[k])}
            if i > 0:
                d["gap"] = abs((xa[k - 1] - xa[k] - length) - (xb[k - 1] - xb[k] - length))
            for q, value in d.items():
                if value > worst[q][0]:
                    worst[q] = (value, i, n)
                if i < len(per) and value > per[i][q]:
                    per[i][q] = value
    out = {}
    for q, (value, i, n) in worst.items():
        out[q] = {"max": value, "vehicle": i, "t_s": round(n * dt, 10)}
    out["per_vehicle"] = per
    return out


def residual(case, sumo, stopgo, rep_sumo, rep_euler):
    """max |(SUMO - stopgo) - (replica SUMO - replica Euler)| for v and gap: what the update
    rule does not explain."""
    count, length = case["vehicles"] + 1, case["length_m"]
    worst_v = worst_gap = 0.0
    for k in range(len(sumo[1])):
        dv = (sumo[1][k] - stopgo[1][k]) - (rep_sumo[1][k] - rep_euler[1][k])
        worst_v = max(worst_v, abs(dv))
        if k % count:
            def gap(run):
                return run[0][k - 1] - run[0][k] - length
            dg = (gap(sumo) - gap(stopgo)) - (gap(rep_sumo) - gap(rep_euler))
            worst_gap = max(worst_gap, abs(dg))
    return {"v": worst_v, "gap": worst_gap}


def shape(case, run):
    """Does a run look like the case: a sine leader, followers behind with positive gaps, the
    wave damped down the platoon?"""
    xs, vs = run
    count, dt, length = case["vehicles"] + 1, case["dt_s"], case["length_m"]
    lead_v = lead_x = 0.0
    min_gap = (math.inf, 0, 0)
    lo = [math.inf] * count
    hi = [-math.inf] * count
    for n in range(case["steps"] + 1):
        x_exact, v_exact = replica.leader_state(case, n * dt)
        base = n * count
        lead_v = max(lead_v, abs(vs[base] - v_exact))
        lead_x = max(lead_x, abs(xs[base] - x_exact))
        for i in range(count):
            v = vs[base + i]
            lo[i] = min(lo[i], v)
            hi[i] = max(hi[i], v)
            if i > 0:
                g = xs[base + i - 1] - xs[base + i] - length
                if g < min_gap[0]:
                    min_gap = (g, i, n)
    probes = sorted({i for i in (1, 2, 5, 10, 20, 50, 100, 200, 500, 1000) if i < count})
    return {
        "leader_max_abs_dv_from_sine_mps": lead_v,
        "leader_max_abs_dx_from_integral_m": lead_x,
        "min_gap_m": {"value": min_gap[0], "vehicle": min_gap[1],
                      "t_s": round(min_gap[2] * dt, 10)},
        "half_peak_to_peak_speed_mps": {str(i): 0.5 * (hi[i] - lo[i]) for i in [0] + probes},
    }


def fmt_diff(d):
    return ("max|dv| %.3e m/s (vehicle %d, t %g s)   max|dgap| %.3e m (vehicle %d, t %g s)   "
            "max|dx| %.3e m" % (d["v"]["max"], d["v"]["vehicle"], d["v"]["t_s"],
                                d["gap"]["max"], d["gap"]["vehicle"], d["gap"]["t_s"],
                                d["x"]["max"]))


def print_per_vehicle(d):
    print("      vehicle   max|dv| m/s   max|dgap| m    max|dx| m")
    for p in d["per_vehicle"]:
        gap = "-" if p["vehicle"] == 0 else "%.3e" % p["gap"]
        print("      %7d   %11.3e   %11s   %10.3e" % (p["vehicle"], p["v"], gap, p["x"]))


def print_shape(name, s):
    amp = ", ".join("%s: %.4f" % kv for kv in s["half_peak_to_peak_speed_mps"].items())
    print("  %s: leader |v - (v* + A sin wt)| <= %.2e m/s, |x - exact| <= %.2e m; min gap %.3f m"
          " (vehicle %d, t %g s)" % (name, s["leader_max_abs_dv_from_sine_mps"],
                                     s["leader_max_abs_dx_from_integral_m"],
                                     s["min_gap_m"]["value"], s["min_gap_m"]["vehicle"],
                                     s["min_gap_m"]["t_s"]))
    print("    speed half peak-to-peak by vehicle (m/s): " + amp)


def run(case_path, fcd_path, csv_path, first):
    with open(case_path, encoding="UTF-8") as f:
        case = json.load(f)
    report = {"case": case, "checks": {}}
    ok = True
    print("IDM platoon: %d followers, dt %g s, %g s; leader v* + A sin(wt), v* %g, A %g, w %g"
          % (case["vehicles"], case["dt_s"], case["duration_s"], case["v_star_mps"],
             case["amplitude_mps"], case["omega_rad_s"]))
    rule = case.get("sumo_update", "semi-implicit")
    print("SUMO's position update: %s; stopgo's: explicit Euler" % rule)
    rep_sumo = replica.simulate(case, rule)
    rep_euler = replica.simulate(case, "euler")
    sumo = read_fcd(fcd_path, case)
    report["sumo_shape"] = shape(case, sumo)
    print_shape("SUMO", report["sumo_shape"])
    sane = (report["sumo_shape"]["min_gap_m"]["value"] > 0
            and report["sumo_shape"]["leader_max_abs_dv_from_sine_mps"] <= REPLICA_TOL_MPS
            and report["sumo_shape"]["leader_max_abs_dx_from_integral_m"] <= REPLICA_TOL_M)
    report["checks"]["sumo_leader_is_the_sine_and_followers_behind"] = sane
    ok &= sane

    def compare(key, title, a, b, tol):
        nonlocal ok
        d = differences(case, a, b, first)
        report[key] = d
        verdict = ""
        if tol is not None:
            passed = d["v"]["max"] <= tol[0] and d["gap"]["max"] <= tol[1]
            report["checks"][key] = passed
            ok &= passed
            verdict = "  [%s: tolerance %.0e m/s, %.0e m]" % ("ok" if passed else "FAILED",
                                                            tol[0], tol[1])
        print("%s%s\n    %s" % (title, verdict, fmt_diff(d)))
        print_per_vehicle(d)

    tol = (REPLICA_TOL_MPS, REPLICA_TOL_M)
    compare("sumo_vs_replica_sumo_rule", "1. SUMO vs replica (%s)" % rule, sumo, rep_sumo, tol)
    stopgo = None
    if csv_path:
        stopgo = read_stopgo_csv(csv_path, case)
        report["stopgo_shape"] = shape(case, stopgo)
        compare("stopgo_vs_replica_euler", "2. stopgo vs replica (explicit Euler)", stopgo,
                rep_euler, tol)
    else:
        print("2. stopgo vs replica (explicit Euler): no stopgo CSV, skipped")
    compare("update_rule_effect", "3. update rule alone: replica %s vs explicit Euler "
            "(expected SUMO - stopgo)" % rule, rep_sumo, rep_euler, None)
    if stopgo is not None:
        compare("sumo_vs_stopgo", "4. SUMO vs stopgo", sumo, stopgo, None)
        r = residual(case, sumo, stopgo, rep_sumo, rep_euler)
        report["unexplained_by_update_rule"] = r
        passed = r["v"] <= 2 * REPLICA_TOL_MPS and r["gap"] <= 2 * REPLICA_TOL_M
        report["checks"]["sumo_minus_stopgo_is_the_update_rule"] = passed
        ok &= passed
        print("    (SUMO - stopgo) - (update-rule effect): max %.3e m/s, %.3e m  [%s]"
              % (r["v"], r["gap"], "ok" if passed else "FAILED"))
    else:
        print("4. SUMO vs stopgo: no stopgo CSV, skipped")
    report["ok"] = ok
    return report


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", required=True, help="case.json written by scenario.py")
    p.add_argument("--sumo-fcd", required=True, help="SUMO FCD XML of the case")
    p.add_argument("--stopgo-csv", help="stopgo trajectory CSV of the same case")
    p.add_argument("--first", type=int, default=5, help="per-vehicle lines for vehicles 0..N")
    p.add_argument("--json", help="write the report here too")
    a = p.parse_args(argv)
    try:
        report = run(a.case, a.sumo_fcd, a.stopgo_csv, a.first)
    except (InputError, OSError, KeyError, json.JSONDecodeError) as e:
        print("compare.py: %s" % e, file=sys.stderr)
        return 2
    if a.json:
        tmp = a.json + ".tmp"
        with open(tmp, "w", encoding="UTF-8") as f:
            json.dump(report, f, indent=1)
        os.replace(tmp, a.json)
    print("comparison: %s" % ("all checks passed" if report["ok"] else "a check FAILED"))
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
