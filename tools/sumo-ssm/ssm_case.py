#!/usr/bin/env python3
"""A braking platoon in SUMO, and SUMO's SSM device as the truth for `stopgo metrics`.

One straight single-lane road; N vehicles start together at t = 0 with equal gaps at one
speed; the leader (Krauss, sigma 0) must stop at a bus-stop-like <stop> ahead and brakes hard
(its decel is high), the IDM followers react. SUMO writes the FCD of every step and, with the
SSM device on every vehicle (TTC only, trajectories on), the TTC of every encounter at every
step. From SSM's TTC values this script computes Minderhoud & Bovy's TET and TIT (the SSM
device has no TET/TIT of its own) and the minimum TTC, then runs `stopgo metrics` on the FCD
file and compares. Standard library only, plus SUMO: on PATH, or the eclipse-sumo package
(pip install eclipse-sumo).

    python3 ssm_case.py --out DIR [--vehicles 10] [--step-length-s 0.1] [--duration-s 30]
                        [--threshold-s 3] [--stopgo BIN] [--no-compare]

Exit status: 0 every check passed, 1 a check failed, 2 bad input, 3 SUMO is not available.
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

LANE_ID = "road_0"
ROAD_M = 2000.0
SPEED_LIMIT_MPS = 30.0
LENGTH_M = 5.0
MIN_GAP_M = 2.0
START_SPEED_MPS = 20.0
START_GAP_M = 20.0  # bumper to bumper: tighter than the IDM's equilibrium (24.6 m at 20 m/s)
LEADER_START_M = 300.0  # front bumper of the leader at t = 0
STOP_AHEAD_M = 40.0  # where the leader must stop, ahead of its start
LEADER_DECEL_MPS2 = 8.0
# SUMO prints every number with this many decimals; TTC from the FCD agrees with SSM's to it.
PRECISION = 6


def find_tool(name):
    path = shutil.which(name)
    if path:
        return path
    try:
        import sumo  # the eclipse-sumo wheel
    except ImportError:
        return None
    candidate = os.path.join(sumo.SUMO_HOME, "bin", name)
    return candidate if os.path.exists(candidate) else None


def write_xml(path, root):
    ET.indent(root)
    ET.ElementTree(root).write(path, encoding="UTF-8", xml_declaration=True)


def generate(out, vehicles, step_length_s, duration_s, threshold_s, netconvert):
    os.makedirs(out, exist_ok=True)
    nod = ET.Element("nodes")
    ET.SubElement(nod, "node", id="a", x="0", y="0")
    ET.SubElement(nod, "node", id="b", x="%g" % ROAD_M, y="0")
    write_xml(os.path.join(out, "road.nod.xml"), nod)
    edg = ET.Element("edges")
    ET.SubElement(edg, "edge", id="road", attrib={"from": "a", "to": "b", "numLanes": "1",
                                                   "speed": "%g" % SPEED_LIMIT_MPS})
    write_xml(os.path.join(out, "road.edg.xml"), edg)
    subprocess.run([netconvert, "--node-files", "road.nod.xml", "--edge-files", "road.edg.xml",
                    "--output-file", "road.net.xml", "--no-turnarounds", "true",
                    "--no-warnings", "true"], cwd=out, check=True, stdout=subprocess.DEVNULL)

    routes = ET.Element("routes")
    ET.SubElement(routes, "vType", id="lead", length="%g" % LENGTH_M, minGap="%g" % MIN_GAP_M,
                  accel="2", decel="%g" % LEADER_DECEL_MPS2, emergencyDecel="9", sigma="0",
                  speedDev="0", carFollowModel="Krauss")
    ET.SubElement(routes, "vType", id="idm", length="%g" % LENGTH_M, minGap="%g" % MIN_GAP_M,
                  accel="1.5", decel="2", emergencyDecel="9", tau="1", delta="4", speedDev="0",
                  carFollowModel="IDM")
    ET.SubElement(routes, "route", id="r", edges="road")
    spacing = START_GAP_M + LENGTH_M
    for i in range(vehicles):
        attrib = {"id": "veh%d" % i, "type": "lead" if i == 0 else "idm", "route": "r",
                  "depart": "0", "departPos": "%.6f" % (LEADER_START_M - i * spacing),
                  "departSpeed": "%g" % START_SPEED_MPS, "departLane": "0",
                  # The start is tighter than SUMO's safe insertion gaps: without this, each
                  # vehicle would wait for room and enter steps later, elsewhere.
                  "insertionChecks": "none"}
        veh = ET.SubElement(routes, "vehicle", attrib=attrib)
        if i == 0:
            stop = LEADER_START_M + STOP_AHEAD_M
            ET.SubElement(veh, "stop", lane=LANE_ID, startPos="%g" % (stop - 1),
                          endPos="%g" % stop, duration="%g" % (2 * duration_s))
    write_xml(os.path.join(out, "platoon.rou.xml"), routes)

    ssm_thresholds = "%g" % threshold_s
    args = ["--net-file", "road.net.xml", "--route-files", "platoon.rou.xml",
            "--step-length", "%g" % step_length_s, "--end", "%g" % duration_s,
            "--precision", "%d" % PRECISION, "--no-step-log", "true",
            "--duration-log.disable", "true", "--collision.action", "warn",
            "--fcd-output", "platoon.fcd.xml", "--fcd-output.attributes", "id,type,pos,speed,lane",
            "--device.ssm.probability", "1", "--device.ssm.measures", "TTC",
            "--device.ssm.thresholds", ssm_thresholds, "--device.ssm.trajectories", "true",
            "--device.ssm.range", "1000", "--device.ssm.file", "ssm.xml",
            "--seed", "1"]
    return args


def ssm_truth(path, threshold_s, step_length_s):
    """TET, TIT and min TTC from the TTC that SSM logged for each ego and its leader, per step.

    With trajectories on, each encounter lists per step its type, TTC, and both positions.
    Type 2 (FOLLOWING_FOLLOWER) is ego driving behind foe; type 3 is the same pair seen from
    the leader's device, and is skipped so that no pair counts twice. Within its range SSM
    also logs vehicles further ahead than the direct leader: of an ego's type-2 encounters at
    one time only the nearest foe is its leader, whose TTC Minderhoud & Bovy's sums take.
    """
    nearest = {}  # (ego, time) -> (distance to foe m, TTC s or None)
    for conflict in ET.parse(path).getroot().iter("conflict"):
        ego = conflict.get("ego")
        spans = {child.tag: child.get("values", "").split() for child in conflict}
        rows = zip(spans["timeSpan"], spans["typeSpan"], spans["TTCSpan"],
                   spans["egoPosition"], spans["foePosition"])
        for t, kind, ttc, ego_xy, foe_xy in rows:
            if kind != "2":
                continue
            distance = float(foe_xy.split(",")[0]) - float(ego_xy.split(",")[0])
            value = None if ttc == "NA" else float(ttc)
            key = (ego, t)
            if key not in nearest or distance < nearest[key][0]:
                nearest[key] = (distance, value)
    tet = tit = 0.0
    min_ttc = None
    per_vehicle = {}
    for (ego, t), (_, value) in sorted(nearest.items()):
        if value is None:
            continue
        if min_ttc is None or value < min_ttc:
            min_ttc = value
        if 0.0 <= value <= threshold_s:
            tet += step_length_s
            tit += (threshold_s - value) * step_length_s
        v = per_vehicle.setdefault(ego, {"tet_s": 0.0, "tit_s2": 0.0, "min_ttc_s": value})
        v["min_ttc_s"] = min(v["min_ttc_s"], value)
        if 0.0 <= value <= threshold_s:
            v["tet_s"] += step_length_s
            v["tit_s2"] += (threshold_s - value) * step_length_s
    return {"tet_s": tet, "tit_s2": tit, "min_ttc_s": min_ttc, "vehicles": per_vehicle}


def compare(truth, stopgo_json):
    """The checks: stopgo's numbers against SSM's. Returns the failures."""
    # SUMO prints TTC's inputs with PRECISION decimals: a TTC from the FCD differs from SSM's
    # own by that rounding, relative 1e-5 at the smallest TTCs here. TET counts samples of
    # dt, so it agrees exactly unless a TTC lies within that rounding of the threshold.
    rel = 1e-5
    failures = []

    def close(name, ours, theirs, tol):
        if ours is None or theirs is None:
            ok = ours is None and theirs is None
        else:
            ok = abs(ours - theirs) <= tol * max(1.0, abs(theirs))
        print("  %-28s stopgo %-22s SSM %-22s %s" % (name, ours, theirs, "ok" if ok else "DIFFERS"))
        if not ok:
            failures.append(name)

    close("TET [s]", stopgo_json["tet_s"], truth["tet_s"], 1e-9)
    close("TIT [s^2]", stopgo_json["tit_s2"], truth["tit_s2"], rel)
    close("min TTC [s]", stopgo_json["min_ttc_s"], truth["min_ttc_s"], rel)
    for v in stopgo_json["vehicles"]:
        mine = truth["vehicles"].get(v.get("name"), {})
        close("%s TET [s]" % v.get("name"), v["tet_s"], mine.get("tet_s", 0.0), 1e-9)
        close("%s TIT [s^2]" % v.get("name"), v["tit_s2"], mine.get("tit_s2", 0.0), rel)
        close("%s min TTC [s]" % v.get("name"), v["min_ttc_s"], mine.get("min_ttc_s"), rel)
    if stopgo_json.get("collided"):
        failures.append("collided")
    return failures


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", required=True)
    p.add_argument("--vehicles", type=int, default=10)
    p.add_argument("--step-length-s", type=float, default=0.1)
    p.add_argument("--duration-s", type=float, default=30.0)
    p.add_argument("--threshold-s", type=float, default=3.0)
    p.add_argument("--stopgo", default=None)
    p.add_argument("--no-compare", action="store_true")
    a = p.parse_args()
    if a.vehicles < 2 or a.step_length_s <= 0 or a.duration_s <= 0 or a.threshold_s <= 0:
        p.error("need at least 2 vehicles and positive step length, duration and threshold")
    sumo, netconvert = find_tool("sumo"), find_tool("netconvert")
    if not sumo or not netconvert:
        print("ssm_case: SUMO not found (pip install eclipse-sumo)", file=sys.stderr)
        return 3
    args = generate(a.out, a.vehicles, a.step_length_s, a.duration_s, a.threshold_s, netconvert)
    subprocess.run([sumo] + args, cwd=a.out, check=True)
    truth = ssm_truth(os.path.join(a.out, "ssm.xml"), a.threshold_s, a.step_length_s)
    truth.update({"description": "TET, TIT and minimum TTC of platoon.fcd.xml as SUMO's SSM "
                  "device measured them (TTC per step of each ego and its direct leader, "
                  "summed after Minderhoud & Bovy by tools/sumo-ssm/ssm_case.py)",
                  "command": "python3 tools/sumo-ssm/ssm_case.py " + " ".join(sys.argv[1:]),
                  "threshold_s": a.threshold_s, "step_length_s": a.step_length_s,
                  "vehicle_count": a.vehicles, "duration_s": a.duration_s,
                  "sumo_version": subprocess.run([sumo, "--version"], capture_output=True,
                                                 text=True).stdout.splitlines()[0]})
    with open(os.path.join(a.out, "ssm-truth.json"), "w") as f:
        json.dump(truth, f, indent=2)
        f.write("\n")
    print("SSM: TET %.6f s, TIT %.6f s^2, min TTC %s s (TTC* = %g s)"
          % (truth["tet_s"], truth["tit_s2"], truth["min_ttc_s"], a.threshold_s))
    if a.no_compare:
        return 0
    stopgo = a.stopgo or shutil.which("stopgo")
    if not stopgo:
        print("ssm_case: no stopgo binary (give --stopgo BIN)", file=sys.stderr)
        return 2
    run = subprocess.run([stopgo, "metrics", "platoon.fcd.xml", "--vtypes", "platoon.rou.xml",
                          "--ttc-threshold", "%g" % a.threshold_s, "--json"],
                         cwd=a.out, capture_output=True, text=True)
    if run.returncode != 0:
        print("ssm_case: stopgo metrics failed (%d): %s" % (run.returncode, run.stderr),
              file=sys.stderr)
        return 1
    ours = json.loads(run.stdout)
    with open(os.path.join(a.out, "stopgo-metrics.json"), "w") as f:
        f.write(run.stdout)
    print("stopgo metrics on the FCD against SSM:")
    failures = compare(truth, ours)
    if failures:
        print("FAILED: %s" % ", ".join(failures))
        return 1
    print("all agree")
    return 0


if __name__ == "__main__":
    sys.exit(main())
