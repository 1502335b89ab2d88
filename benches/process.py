#!/usr/bin/env python3
"""Whole-process wall times of the speed goals (docs/performance.md): start-up, scenario
parsing, sampling, the run and the summary, as a user sees them.

Every case is run `--runs` times; when several binaries are given (say a build from before a
change and one from after), their runs alternate, so that the load of the machine falls on
all of them alike. Prints the median and the minimum wall time, the median CPU time and the
vehicle-steps per second at the median wall time, and the machine's load before and after:
other work on the two cores slows everything, threads most.

    python3 benches/process.py                       # target/release/stopgo, every case
    python3 benches/process.py --cases ring_rk4_1000 idm_euler_1000 --bin OLD --bin NEW
"""

import argparse
import os
import resource
import statistics
import subprocess
import tempfile
import time

S = "benches/scenarios"
# name: (scenario, extra arguments, vehicle-steps, environment)
CASES = {
    "ring_rk4_1000": (f"{S}/ring-fvdm-1000.json", [], 1000 * 3000, {}),
    "ring_euler_1000": (f"{S}/ring-fvdm-1000-euler.json", [], 1000 * 3000, {}),
    "idm_euler_1000": (f"{S}/idm-platoon-1000.json", [], 1000 * 3000, {}),
    "idm_euler_1000_mcap": (f"{S}/idm-platoon-1000.json", ["--out", "{tmp}/run.mcap", "--force"],
                            1000 * 3000, {}),
    "ring_rk4_1000_75s": (f"{S}/ring-fvdm-1000.json", ["--duration", "75"], 1000 * 750, {}),
    "ring_rk4_1000_1200s": (f"{S}/ring-fvdm-1000.json", ["--duration", "1200"], 1000 * 12000, {}),
    "ring_rk4_100000_1thread": (f"{S}/ring-fvdm-100000.json", [], 100000 * 300,
                                {"RAYON_NUM_THREADS": "1"}),
    "ring_rk4_100000_2threads": (f"{S}/ring-fvdm-100000.json", [], 100000 * 300,
                                 {"RAYON_NUM_THREADS": "2"}),
    "ring_rk4_1000000_1thread": (f"{S}/ring-fvdm-1000000.json", [], 1000000 * 30,
                                 {"RAYON_NUM_THREADS": "1"}),
    "ring_rk4_1000000_2threads": (f"{S}/ring-fvdm-1000000.json", [], 1000000 * 30,
                                  {"RAYON_NUM_THREADS": "2"}),
}
DEFAULT = list(CASES)


def once(binary, case, tmp):
    scenario, extra, _, env = CASES[case]
    args = [binary, "run", scenario, "--quiet"] + [a.replace("{tmp}", tmp) for a in extra]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL, env={**os.environ, **env})
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, after.ru_maxrss


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--bin", action="append", help="binary to time (repeatable)")
    p.add_argument("--cases", nargs="+", default=DEFAULT, choices=list(CASES))
    p.add_argument("--runs", type=int, default=15)
    a = p.parse_args()
    binaries = a.bin or ["target/release/stopgo"]
    print("load before:", os.getloadavg())
    with tempfile.TemporaryDirectory() as tmp:
        for case in a.cases:
            runs = a.runs if CASES[case][2] <= 3e7 else max(3, a.runs // 5)
            results = {b: [] for b in binaries}
            for b in binaries:  # warm-up (page cache, CPU frequency)
                once(b, case, tmp)
            for _ in range(runs):
                for b in binaries:
                    results[b].append(once(b, case, tmp))
            for b in binaries:
                walls = [r[0] for r in results[b]]
                cpus = [r[1] for r in results[b]]
                med = statistics.median(walls)
                rate = CASES[case][2] / med / 1e6
                print(f"{case:<28} {os.path.basename(b):<14} wall median {med * 1e3:8.1f} ms "
                      f"min {min(walls) * 1e3:8.1f} ms  cpu median {statistics.median(cpus) * 1e3:8.1f} ms"
                      f"  {rate:6.2f} M vehicle-steps/s")
    print("load after:", os.getloadavg())


if __name__ == "__main__":
    main()
