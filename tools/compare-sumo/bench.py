#!/usr/bin/env python3
"""Run the IDM platoon in SUMO and in stopgo, time both as whole processes, compare.

Called by run.sh (which installs SUMO first); standard library only:

    python3 bench.py --work DIR --sumo-home SUMO_HOME [--stopgo BIN] [--vehicles 1000]
                     [--duration-s 300] [--repeat 3] [--sumo-update ballistic|semi-implicit]
                     [--no-timing] [--no-compare]

Timed runs, alternating within each round so that a change of machine load hits both:
    SUMO no output | stopgo no output | SUMO FCD XML | stopgo MCAP | SUMO SSM (TTC < 3 s)
Wall time is measured around the whole child process (fork to exit), peak RSS from that
child's own rusage (os.wait4), so neither includes this script. The table reports the median
and the fastest of the rounds; ratios use the medians.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import compare
import scenario

# (label, what stopgo run writes) - the stopgo runs of the timing table.
STOPGO_KINDS = {"none": [], "mcap": ["--out", "stopgo.mcap"]}
# What each timed run must leave behind; removed before the run, so a run that exits 0 without
# writing it is caught instead of timed as if it had (the no-output runs write their stdout).
OUTPUTS = {("sumo", "none"): None, ("sumo", "fcd"): "fcd.xml", ("sumo", "ssm"): "ssm.xml",
           ("stopgo", "none"): "stopgo-none.out", ("stopgo", "mcap"): "stopgo.mcap"}
# (SUMO run, stopgo run, what is compared, goal or None).
PAIRS = [
    ("none", "none", "no output", 20.0),
    ("fcd", "mcap", "trajectory of every step (SUMO FCD XML / stopgo MCAP)", 20.0),
    ("ssm", "none", "TTC on every vehicle (SUMO SSM device / stopgo's streaming metrics)", None),
]


def sumo_args(kind):
    """Output options of each SUMO run (the case itself is in platoon.sumocfg)."""
    if kind == "none":
        return []
    if kind == "fcd":
        # SUMO's default FCD: every vehicle, every step, default attributes and precision.
        return ["--fcd-output", "fcd.xml"]
    if kind == "ssm":
        return ["--device.ssm.probability", "1", "--device.ssm.measures", "TTC",
                "--device.ssm.thresholds", "3", "--device.ssm.file", "ssm.xml"]
    if kind == "compare":
        # Not timed: enough digits for the comparison, only the attributes it reads.
        return ["--fcd-output", "fcd-compare.xml", "--precision", "8",
                "--fcd-output.attributes", "id,pos,speed,lane,acceleration"]
    raise ValueError(kind)


def run_child(cmd, cwd, log_name):
    """Run one process; wall time (s), peak RSS (MiB), exit code, 1-min load before."""
    load = os.getloadavg()[0]
    out_path = os.path.join(cwd, log_name + ".out")
    err_path = os.path.join(cwd, log_name + ".err")
    with open(out_path, "wb") as out, open(err_path, "wb") as err:
        start = time.perf_counter()
        child = subprocess.Popen(cmd, cwd=cwd, stdout=out, stderr=err)
        _, status, usage = os.wait4(child.pid, 0)
        wall = time.perf_counter() - start
    child.returncode = os.waitstatus_to_exitcode(status)
    # Linux reports ru_maxrss in KiB.
    return {"wall_s": wall, "peak_rss_mib": usage.ru_maxrss / 1024.0,
            "exit": child.returncode, "load_1min": load, "stderr": err_path}


def remove(case_dir, output):
    """Delete an earlier run's output, so that only this run's can be found afterwards."""
    if output is not None and os.path.isfile(os.path.join(case_dir, output)):
        os.remove(os.path.join(case_dir, output))


def wrote(case_dir, output):
    """Did the run leave a non-empty `output` (None: nothing was asked)?"""
    if output is None:
        return True
    path = os.path.join(case_dir, output)
    return os.path.isfile(path) and os.path.getsize(path) > 0


def first_line(path):
    """The first non-empty line of a log (clap and SUMO put the reason there)."""
    try:
        with open(path, encoding="UTF-8", errors="replace") as f:
            lines = [line.strip() for line in f if line.strip()]
        return lines[0] if lines else ""
    except OSError:
        return ""


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--work", required=True, help="work directory (cases are written inside)")
    p.add_argument("--sumo-home", required=True)
    p.add_argument("--stopgo", help="stopgo binary; absent or failing: SUMO side only")
    p.add_argument("--vehicles", type=int, default=1000)
    p.add_argument("--duration-s", type=float, default=300.0)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--sumo-update", choices=scenario.SUMO_UPDATES, default="ballistic")
    p.add_argument("--first", type=int, default=5)
    p.add_argument("--no-timing", action="store_true")
    p.add_argument("--no-compare", action="store_true")
    p.add_argument("--install-s", type=float, help="recorded in bench.json")
    a = p.parse_args(argv)
    if a.repeat < 1:
        p.error("--repeat must be >= 1")

    bin_dir = os.path.join(a.sumo_home, "bin")
    sumo = os.path.join(bin_dir, "sumo")
    case_dir = os.path.join(a.work, "idm-platoon-%d-%gs-%s" % (a.vehicles, a.duration_s,
                                                               a.sumo_update))
    case = scenario.generate(case_dir, a.vehicles, a.duration_s,
                             os.path.join(bin_dir, "netconvert"), a.sumo_update)
    vehicle_steps = (case["vehicles"] + 1) * case["steps"]
    print("case %s: %d followers + leader, %d steps of %g s = %.3g vehicle-steps; SUMO "
          "update %s" % (case_dir, case["vehicles"], case["steps"], case["dt_s"], vehicle_steps,
                         a.sumo_update))
    results = {"case": case, "vehicle_steps": vehicle_steps, "install_s": a.install_s,
               "sumo": {}, "stopgo": {}, "stopgo_available": False}

    # stopgo: the CSV run (needed for the comparison) doubles as the check that `stopgo run`
    # exists; until it does, everything else still runs on SUMO's side.
    stopgo_ok = False
    if a.stopgo and os.path.isfile(a.stopgo):
        remove(case_dir, "stopgo.csv")
        r = run_child([a.stopgo, "run", "stopgo-scenario.json", "--csv", "stopgo.csv",
                       "--force", "--quiet"], case_dir, "stopgo-csv")
        stopgo_ok = r["exit"] == 0 and wrote(case_dir, "stopgo.csv")
        if r["exit"] == 0 and not stopgo_ok:
            print("stopgo: `stopgo run --csv` exited 0 but wrote no stopgo.csv; skipping the "
                  "stopgo side")
        elif stopgo_ok:
            print("stopgo run --csv: %.2f s" % r["wall_s"])
        else:
            print("stopgo: `stopgo run` failed (exit %d: %s); skipping the stopgo side"
                  % (r["exit"], first_line(r["stderr"])))
    else:
        print("stopgo: no binary at %s; skipping the stopgo side" % a.stopgo)
    results["stopgo_available"] = stopgo_ok

    if not a.no_timing:
        load = os.getloadavg()[0]
        if load > 0.5:
            print("note: 1-minute load average is %.2f before timing: other processes share "
                  "the CPU and the times below are noisy" % load)
        order = [("sumo", "none"), ("stopgo", "none"), ("sumo", "fcd"), ("stopgo", "mcap"),
                 ("sumo", "ssm")]
        for rnd in range(a.repeat):
            for prog, kind in order:
                if prog == "stopgo" and not stopgo_ok:
                    continue
                if prog == "sumo":
                    cmd = [sumo, "-c", "platoon.sumocfg"] + sumo_args(kind)
                else:
                    cmd = ([a.stopgo, "run", "stopgo-scenario.json", "--force", "--quiet"]
                           + STOPGO_KINDS[kind])
                output = OUTPUTS[(prog, kind)]
                remove(case_dir, output)
                r = run_child(cmd, case_dir, "%s-%s" % (prog, kind))
                if r["exit"] != 0:
                    raise SystemExit("%s %s failed (exit %d): %s" % (prog, kind, r["exit"],
                                                                     first_line(r["stderr"])))
                r["output_written"] = wrote(case_dir, output)
                results[prog].setdefault(kind, []).append(r)
                print("  round %d  %-6s %-4s %8.2f s  %8.1f MiB  load %.2f%s"
                      % (rnd + 1, prog, kind, r["wall_s"], r["peak_rss_mib"], r["load_1min"],
                         "" if r["output_written"] else "  (wrote no %s!)" % output))
        print_table(results)

    if not a.no_compare:
        remove(case_dir, "fcd-compare.xml")
        r = run_child([sumo, "-c", "platoon.sumocfg"] + sumo_args("compare"), case_dir,
                      "sumo-compare")
        if r["exit"] != 0:
            raise SystemExit("SUMO comparison run failed: %s" % first_line(r["stderr"]))
        argv = ["--case", os.path.join(case_dir, "case.json"),
                "--sumo-fcd", os.path.join(case_dir, "fcd-compare.xml"),
                "--first", str(a.first), "--json", os.path.join(case_dir, "compare.json")]
        if stopgo_ok:
            argv += ["--stopgo-csv", os.path.join(case_dir, "stopgo.csv")]
        results["compare_exit"] = compare.main(argv)

    out = os.path.join(case_dir, "bench.json")
    with open(out + ".tmp", "w", encoding="UTF-8") as f:
        json.dump(results, f, indent=1)
    os.replace(out + ".tmp", out)
    print("results: %s" % out)
    return results.get("compare_exit", 0)


def summary(runs):
    walls = [r["wall_s"] for r in runs]
    return {"median_s": statistics.median(walls), "min_s": min(walls),
            "peak_rss_mib": max(r["peak_rss_mib"] for r in runs)}


def print_table(results):
    steps = results["vehicle_steps"]
    print("\nwhole-process wall time, %d rounds (median / fastest), vehicle-steps/s from the "
          "median" % max(len(v) for v in results["sumo"].values()))
    print("  %-7s %-5s %9s %9s %14s %11s" % ("program", "run", "median s", "min s",
                                             "veh-steps/s", "peak MiB"))
    stats = {}
    for prog in ("sumo", "stopgo"):
        for kind, runs in results[prog].items():
            s = summary(runs)
            written = all(r["output_written"] for r in runs)
            # A run that did not write what it was asked to is listed but never compared.
            if written:
                stats[(prog, kind)] = s
            print("  %-7s %-5s %9.3f %9.3f %14.4g %11.1f%s"
                  % (prog, kind, s["median_s"], s["min_s"], steps / s["median_s"],
                     s["peak_rss_mib"], "" if written else "  NOT VALID: wrote no %s"
                     % OUTPUTS[(prog, kind)]))
    results["summary"] = {"%s_%s" % k: v for k, v in stats.items()}
    ratios = {}
    for sumo_kind, stopgo_kind, what, goal in PAIRS:
        if ("sumo", sumo_kind) not in stats:
            continue
        if ("stopgo", stopgo_kind) not in stats:
            print("  ratio, %s: no valid stopgo run" % what)
            continue
        s, g = stats[("sumo", sumo_kind)], stats[("stopgo", stopgo_kind)]
        ratio = s["median_s"] / g["median_s"]
        mem = s["peak_rss_mib"] / g["peak_rss_mib"]
        ratios[sumo_kind] = {"time": ratio, "memory": mem}
        verdict = "" if goal is None else ("  (goal >= %gx: %s)" % (goal, "met" if ratio >= goal
                                                                      else "NOT met"))
        print("  ratio, %s: SUMO/stopgo time %.1fx, peak memory %.1fx%s"
              % (what, ratio, mem, verdict))
    results["ratios"] = ratios
    print()


if __name__ == "__main__":
    sys.exit(main())
