"""The platoon case recomputed in plain Python under each update rule (standard library only).

One line, the position update, separates SUMO's run from stopgo's; this module computes the
case each way from the same equations, so the comparison can tell "the two programs disagree"
apart from "the two update rules disagree":

    a_n = IDM(gap_n, v_n, v_{i-1,n})      the same everywhere (SUMO's MSCFModel_IDM with one
                                          internal step, stopgo's crates/model/src/hdv/idm.rs)
    v_{n+1} = v_n + dt a_n                (SUMO clips at 0; never reached in this case)
    "ballistic"      x_{n+1} = x_n + dt (v_n + v_{n+1}) / 2    SUMO --step-method.ballistic
    "semi-implicit"  x_{n+1} = x_n + dt v_{n+1}                SUMO's default ("Euler")
    "euler"          x_{n+1} = x_n + dt v_n                    stopgo's time.method euler

The leader is the same in both: its exact speed v* + A sin(w t) and the exact integral of it.
Vehicles update synchronously from the state at t_n (SUMO plans every move before it executes
any; stopgo's integrator evaluates every right-hand side at t_n).
"""

import math
from array import array

RULES = ("ballistic", "semi-implicit", "euler")


def leader_state(case, t_s):
    """Leader position relative to its start and speed, exact."""
    a, w, v_star = case["amplitude_mps"], case["omega_rad_s"], case["v_star_mps"]
    return v_star * t_s + a / w * (1.0 - math.cos(w * t_s)), v_star + a * math.sin(w * t_s)


def simulate(case, rule):
    """Positions (relative to the leader's start) and speeds, flat arrays indexed
    `n * (N + 1) + i` for step n = 0..steps and vehicle i = 0 (leader)..N."""
    if rule not in RULES:
        raise ValueError("rule is one of %s" % ", ".join(RULES))
    p = case["idm"]
    v0, t_h, a_max, s0, delta = (p["v0_mps"], p["time_headway_s"], p["a_mps2"], p["s0_m"],
                                 p["delta"])
    two_sqrt_ab = 2.0 * math.sqrt(p["a_mps2"] * p["b_mps2"])
    length, dt, steps, n_f = case["length_m"], case["dt_s"], case["steps"], case["vehicles"]
    spacing = case["equilibrium_spacing_m"]
    count = n_f + 1
    x = [-i * spacing for i in range(count)]
    v = [case["v_star_mps"]] * count
    xs = array("d", x)
    vs = array("d", v)
    # Weight of the new speed in the position update: 1/2, 1 or 0.
    w_new = {"ballistic": 0.5, "semi-implicit": 1.0, "euler": 0.0}[rule]
    sumo = rule != "euler"
    for n in range(steps):
        # Every acceleration from the state at t_n, then every update.
        acc = [0.0] * count
        for i in range(1, count):
            vi = v[i]
            gap = x[i - 1] - x[i] - length
            s_star = s0 + max(0.0, vi * t_h + vi * (vi - v[i - 1]) / two_sqrt_ab)
            r = max(vi, 0.0) / v0
            acc[i] = a_max * (1.0 - r ** delta - (s_star / gap) ** 2)
        for i in range(1, count):
            v_new = v[i] + dt * acc[i]
            if sumo:
                v_new = max(0.0, v_new)
            x[i] += dt * (w_new * v_new + (1.0 - w_new) * v[i])
            v[i] = v_new
        x[0], v[0] = leader_state(case, (n + 1) * dt)
        xs.extend(x)
        vs.extend(v)
    return xs, vs
