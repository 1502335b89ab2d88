#!/usr/bin/env python3
"""Write the IDM platoon case for SUMO and for stopgo (standard library only).

One straight single-lane road, one leader whose speed is v* + A sin(w t), N IDM followers
starting at their equilibrium spacing at v*. Everything SUMO needs is written here from
scratch (no SUMO file is copied from anywhere): the plain network (.nod.xml/.edg.xml, turned
into .net.xml by SUMO's own netconvert), the vehicle types and followers (.rou.xml), the
leader's prescribed trajectory (an FCD file replayed natively by SUMO's fcd-replay device),
a .sumocfg, and the matching stopgo scenario (docs/format.md §3). `case.json` records every
number so that compare.py and bench.py need nothing else.

    python3 scenario.py --out DIR [--vehicles 1000] [--duration-s 300] [--netconvert PATH]
                        [--sumo-update ballistic|semi-implicit]
"""

import argparse
import json
import math
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

# The case, in SI units. SUMO's IDM names: accel = a, decel = b, tau = T (time headway),
# minGap = s0, delta; v0 is the lane speed limit times speedFactor (both pinned, see README).
IDM = {
    "v0_mps": 30.0,
    "time_headway_s": 1.0,
    "a_mps2": 1.0,
    "b_mps2": 1.5,
    "s0_m": 2.0,
    "delta": 4.0,
}
LENGTH_M = 5.0
V_STAR_MPS = 20.0
AMPLITUDE_MPS = 1.0
OMEGA_RAD_S = 0.2
DT_S = 0.1
# Free road behind the last follower and beyond the leader's furthest point, m: vehicles never
# meet an edge end (the leader's lookahead and the followers' insertion both stay on the lane).
MARGIN_M = 200.0
LANE_ID = "road_0"
# SUMO's two position updates (README): ballistic is the closer one to stopgo's explicit Euler.
SUMO_UPDATES = ("ballistic", "semi-implicit")


def equilibrium_gap_m(v_mps):
    """IDM equilibrium gap s_e(v) = (s0 + v T) / sqrt(1 - (v/v0)^delta), bumper to bumper."""
    free = 1.0 - (v_mps / IDM["v0_mps"]) ** IDM["delta"]
    return (IDM["s0_m"] + v_mps * IDM["time_headway_s"]) / math.sqrt(free)


def leader_state(t_s):
    """Leader position relative to its start (exact integral of its speed) and speed."""
    x = V_STAR_MPS * t_s + AMPLITUDE_MPS / OMEGA_RAD_S * (1.0 - math.cos(OMEGA_RAD_S * t_s))
    v = V_STAR_MPS + AMPLITUDE_MPS * math.sin(OMEGA_RAD_S * t_s)
    return x, v


def fmt(x):
    """Shortest text that reads back to the same float (SUMO parses doubles in full)."""
    return repr(float(x))


def write_xml(path, root):
    ET.indent(root)
    ET.ElementTree(root).write(path, encoding="UTF-8", xml_declaration=True)


def stopgo_scenario(vehicles, duration_s):
    """The same case in stopgo's scenario format (docs/format.md §3)."""
    return {
        "format": 1,
        "name": "idm-platoon-%d" % vehicles,
        "equilibrium_speed_mps": V_STAR_MPS,
        "leader": {
            "length_m": LENGTH_M,
            "perturbation": [
                {
                    "type": "sine",
                    "amplitude_mps": AMPLITUDE_MPS,
                    "omega_rad_s": OMEGA_RAD_S,
                    "start_s": 0.0,
                    "end_s": None,
                }
            ],
        },
        "vehicles": [
            {
                "type": "hdv",
                "count": vehicles,
                "length_m": LENGTH_M,
                "model": dict({"type": "idm"}, **IDM, tau_s=0.0),
            }
        ],
        "time": {"dt_s": DT_S, "duration_s": duration_s, "method": "euler", "record_every": 1},
    }


def generate(out, vehicles, duration_s, netconvert, sumo_update="ballistic"):
    if sumo_update not in SUMO_UPDATES:
        raise SystemExit("SUMO's update is one of %s" % ", ".join(SUMO_UPDATES))
    os.makedirs(out, exist_ok=True)
    steps = int(round(duration_s / DT_S))
    if vehicles < 1 or steps < 1 or abs(steps * DT_S - duration_s) > 1e-9:
        raise SystemExit("need >= 1 vehicle and a duration that is a whole number of 0.1 s steps")

    spacing_m = equilibrium_gap_m(V_STAR_MPS) + LENGTH_M
    # Leader's front at t = 0; the last follower's front sits MARGIN_M after the lane start.
    leader_start_m = MARGIN_M + vehicles * spacing_m
    # The leader's furthest point: v* T + 2A/w bounds the integral of v* + A sin.
    lane_length_m = leader_start_m + V_STAR_MPS * duration_s + 2 * AMPLITUDE_MPS / OMEGA_RAD_S
    lane_length_m = math.ceil(lane_length_m + MARGIN_M)

    # Network: plain XML, then netconvert. The lane speed limit is v0 (IDM's desired speed).
    nodes = ET.Element("nodes")
    ET.SubElement(nodes, "node", id="start", x="0", y="0", type="priority")
    ET.SubElement(nodes, "node", id="end", x=str(lane_length_m), y="0", type="priority")
    write_xml(os.path.join(out, "road.nod.xml"), nodes)
    edges = ET.Element("edges")
    ET.SubElement(edges, "edge", id="road", attrib={"from": "start", "to": "end"},
                  numLanes="1", speed=fmt(IDM["v0_mps"]))
    write_xml(os.path.join(out, "road.edg.xml"), edges)
    subprocess.run(
        [netconvert, "--node-files", "road.nod.xml", "--edge-files", "road.edg.xml",
         "--output-file", "road.net.xml", "--no-turnarounds", "true", "--no-internal-links",
         "true", "--offset.disable-normalization", "true", "--no-warnings", "true"],
        cwd=out, check=True, stdout=subprocess.DEVNULL)
    lane = None
    for _, el in ET.iterparse(os.path.join(out, "road.net.xml")):
        if el.tag == "lane" and el.get("id") == LANE_ID:
            lane = el
            break
    if lane is None:
        raise SystemExit("netconvert wrote no lane %s" % LANE_ID)
    net_length_m = float(lane.get("length"))
    (x0, y0), (x1, y1) = [tuple(map(float, p.split(","))) for p in lane.get("shape").split()]
    if abs(y1 - y0) > 1e-9 or x1 <= x0 or net_length_m < leader_start_m + V_STAR_MPS * duration_s:
        raise SystemExit("unexpected lane geometry from netconvert: %s" % lane.attrib)

    # Vehicle types and followers. speedFactor 1 without deviation: every driver's v0 is the
    # lane limit; sigma 0 (IDM does not dawdle, but say so); stepping = dt so that SUMO's IDM
    # takes one internal step per simulation step.
    common = {
        "carFollowModel": "IDM", "accel": fmt(IDM["a_mps2"]), "decel": fmt(IDM["b_mps2"]),
        "tau": fmt(IDM["time_headway_s"]), "minGap": fmt(IDM["s0_m"]),
        "delta": fmt(IDM["delta"]), "stepping": fmt(DT_S), "length": fmt(LENGTH_M),
        "speedFactor": "1", "speedDev": "0", "sigma": "0",
    }
    # The types go in an additional file: the fcd-replay device builds the leader before the
    # route files are read, and needs its type then.
    types = ET.Element("additional")
    ET.SubElement(types, "vType", id="idm", maxSpeed=fmt(IDM["v0_mps"]), **common)
    # The leader only replays its trace; a high maxSpeed keeps SUMO from clipping it.
    ET.SubElement(types, "vType", id="leader", maxSpeed="50", color="1,0,0", **common)
    write_xml(os.path.join(out, "types.add.xml"), types)
    routes = ET.Element("routes")
    ET.SubElement(routes, "route", id="r", edges="road")
    for i in range(1, vehicles + 1):
        ET.SubElement(routes, "vehicle", id=str(i), type="idm", route="r", depart="0",
                      departLane="0", departPos=fmt(leader_start_m - i * spacing_m),
                      departSpeed=fmt(V_STAR_MPS))
    write_xml(os.path.join(out, "platoon.rou.xml"), routes)

    # The leader's trace as FCD for the fcd-replay device: front position on the lane and
    # speed at every step, the position being the exact integral of the speed (as stopgo's
    # leader). Written as text, a few lines per step: no need for a tree.
    with open(os.path.join(out, "leader.fcd.xml"), "w", encoding="UTF-8") as f:
        f.write('<?xml version="1.0" encoding="UTF-8"?>\n<fcd-export>\n')
        for n in range(steps + 1):
            t = n * DT_S
            x, v = leader_state(t)
            pos = leader_start_m + x
            f.write('  <timestep time="%s">\n    <vehicle id="0" type="leader" x="%s" y="%s" '
                    'angle="90" lane="%s" pos="%s" speed="%s"/>\n  </timestep>\n'
                    % (fmt(round(t, 10)), fmt(x0 + pos), fmt(y0), LANE_ID, fmt(pos), fmt(v)))
        f.write("</fcd-export>\n")

    # The configuration shared by every run; outputs are added on the command line.
    cfg = ET.Element("configuration")
    inp = ET.SubElement(cfg, "input")
    ET.SubElement(inp, "net-file", value="road.net.xml")
    ET.SubElement(inp, "route-files", value="platoon.rou.xml")
    ET.SubElement(inp, "additional-files", value="types.add.xml")
    tim = ET.SubElement(cfg, "time")
    ET.SubElement(tim, "begin", value="0")
    # SUMO stops before the step at `end`: one more step gives the same number of moves as
    # stopgo (steps) and records t = 0 .. duration.
    ET.SubElement(tim, "end", value=fmt(round(duration_s + DT_S, 10)))
    ET.SubElement(tim, "step-length", value=fmt(DT_S))
    proc = ET.SubElement(cfg, "processing")
    # x_{n+1} = x_n + dt (v_n + v_{n+1})/2 (ballistic) or x_n + dt v_{n+1} (SUMO's default).
    ET.SubElement(proc, "step-method.ballistic",
                  value="true" if sumo_update == "ballistic" else "false")
    ET.SubElement(proc, "default.action-step-length", value=fmt(DT_S))
    ET.SubElement(proc, "collision.action", value="warn")
    # Only the replayed leader has no departSpeed of its own: it starts at v* like stopgo's.
    ET.SubElement(proc, "default.departspeed", value=fmt(V_STAR_MPS))
    dev = ET.SubElement(cfg, "fcd_replay_device")
    ET.SubElement(dev, "device.fcd-replay.files", value="leader.fcd.xml")
    rep = ET.SubElement(cfg, "report")
    ET.SubElement(rep, "no-step-log", value="true")
    ET.SubElement(rep, "duration-log.disable", value="true")
    write_xml(os.path.join(out, "platoon.sumocfg"), cfg)

    with open(os.path.join(out, "stopgo-scenario.json"), "w", encoding="UTF-8") as f:
        json.dump(stopgo_scenario(vehicles, duration_s), f, indent=2)
        f.write("\n")

    case = {
        "vehicles": vehicles, "duration_s": duration_s, "dt_s": DT_S, "steps": steps,
        "sumo_update": sumo_update,
        "idm": IDM, "length_m": LENGTH_M, "v_star_mps": V_STAR_MPS,
        "amplitude_mps": AMPLITUDE_MPS, "omega_rad_s": OMEGA_RAD_S,
        "equilibrium_spacing_m": spacing_m, "equilibrium_gap_m": spacing_m - LENGTH_M,
        "leader_start_m": leader_start_m, "lane_id": LANE_ID, "lane_length_m": net_length_m,
    }
    with open(os.path.join(out, "case.json"), "w", encoding="UTF-8") as f:
        json.dump(case, f, indent=2)
        f.write("\n")
    return case


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, help="directory to write into")
    p.add_argument("--vehicles", type=int, default=1000, help="IDM followers behind the leader")
    p.add_argument("--duration-s", type=float, default=300.0)
    p.add_argument("--netconvert", default="netconvert")
    p.add_argument("--sumo-update", choices=SUMO_UPDATES, default="ballistic")
    a = p.parse_args()
    case = generate(a.out, a.vehicles, a.duration_s, a.netconvert, a.sumo_update)
    print("case: %d followers, %g s, spacing %.4f m, lane %.0f m -> %s"
          % (case["vehicles"], case["duration_s"], case["equilibrium_spacing_m"],
             case["lane_length_m"], a.out), file=sys.stderr)


if __name__ == "__main__":
    main()
