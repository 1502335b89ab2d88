"""Tests of the comparison tool that need no SUMO: python3 -m unittest discover tools/compare-sumo

Each checks against an independent truth: closed forms of the IDM and of the update rules,
or small inputs written by hand.
"""

import math
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import compare  # noqa: E402
import replica  # noqa: E402
import scenario  # noqa: E402


def small_case(vehicles=3, steps=50, amplitude=1.0):
    spacing = scenario.equilibrium_gap_m(scenario.V_STAR_MPS) + scenario.LENGTH_M
    return {"vehicles": vehicles, "duration_s": steps * 0.1, "dt_s": 0.1, "steps": steps,
            "sumo_update": "ballistic", "idm": dict(scenario.IDM), "length_m": 5.0,
            "v_star_mps": 20.0, "amplitude_mps": amplitude, "omega_rad_s": 0.2,
            "equilibrium_spacing_m": spacing, "equilibrium_gap_m": spacing - 5.0,
            "leader_start_m": 1000.0, "lane_id": "road_0"}


class ClosedForms(unittest.TestCase):
    def test_equilibrium_gap_closed_form(self):
        # (s0 + v T) / sqrt(1 - (v/v0)^4) at v = 20, v0 = 30: 22 / sqrt(65/81) = 198 / sqrt(65).
        self.assertAlmostEqual(scenario.equilibrium_gap_m(20.0), 198.0 / math.sqrt(65.0),
                               places=12)

    def test_steady_leader_keeps_every_rule_in_equilibrium(self):
        # At the equilibrium gap the IDM acceleration is 0: nothing may move off it.
        case = small_case(amplitude=0.0)
        count = case["vehicles"] + 1
        for rule in replica.RULES:
            xs, vs = replica.simulate(case, rule)
            for n in (0, case["steps"]):
                for i in range(count):
                    k = n * count + i
                    self.assertAlmostEqual(vs[k], 20.0, places=9, msg=rule)
                    self.assertAlmostEqual(xs[k], 20.0 * n * 0.1 - i * case[
                        "equilibrium_spacing_m"], places=7, msg=rule)

    def test_leader_is_the_sine_and_its_integral(self):
        case = small_case()
        x, v = replica.leader_state(case, 7.0)
        self.assertAlmostEqual(v, 20.0 + math.sin(1.4), places=12)
        self.assertAlmostEqual(x, 140.0 + 5.0 * (1.0 - math.cos(1.4)), places=10)
        # d/dt of the position is the speed (central difference).
        h = 1e-5
        xp, _ = replica.leader_state(case, 7.0 + h)
        xm, _ = replica.leader_state(case, 7.0 - h)
        self.assertAlmostEqual((xp - xm) / (2 * h), v, places=6)

    def test_one_step_of_each_rule_by_hand(self):
        # At t = 0 the follower is in equilibrium (a_0 = 0), so every rule gives x_1 = x_0 + 2,
        # v_1 = 20. a_1 comes from the leader's exact state at t = 0.1; the three rules then
        # differ only in how x_2 uses v_1 and v_2.
        case = small_case(vehicles=1, steps=2)
        p = case["idm"]
        count = 2
        results = {rule: replica.simulate(case, rule) for rule in replica.RULES}
        x_l1, v_l1 = replica.leader_state(case, 0.1)
        gap1 = x_l1 - (-case["equilibrium_spacing_m"] + 2.0) - 5.0
        s_star = p["s0_m"] + 20.0 * p["time_headway_s"] + 20.0 * (20.0 - v_l1) / (
            2 * math.sqrt(p["a_mps2"] * p["b_mps2"]))
        a1 = p["a_mps2"] * (1 - (20.0 / 30.0) ** 4 - (s_star / gap1) ** 2)
        v2 = 20.0 + 0.1 * a1
        x1 = -case["equilibrium_spacing_m"] + 2.0
        want = {"euler": x1 + 0.1 * 20.0, "semi-implicit": x1 + 0.1 * v2,
                "ballistic": x1 + 0.05 * (20.0 + v2)}
        for rule, (xs, vs) in results.items():
            self.assertAlmostEqual(vs[2 * count + 1], v2, places=12, msg=rule)
            self.assertAlmostEqual(xs[2 * count + 1], want[rule], places=10, msg=rule)


class Readers(unittest.TestCase):
    def write(self, text, suffix):
        f = tempfile.NamedTemporaryFile("w", suffix=suffix, delete=False)
        f.write(text)
        f.close()
        self.addCleanup(os.unlink, f.name)
        return f.name

    def test_stopgo_csv_positions_become_relative_to_the_leader_start(self):
        case = small_case(vehicles=1, steps=1)
        path = self.write("t,vehicle,kind,x,v,a,spacing,gap\n"
                          "0,0,leader,100,20,0,,\n0,1,hdv,70,20,0,30,25\n"
                          "0.1,0,leader,102,20.5,0,,\n0.1,1,hdv,72,19.5,0,30,25\n", ".csv")
        xs, vs = compare.read_stopgo_csv(path, case)
        self.assertEqual(list(xs), [0.0, -30.0, 2.0, -28.0])
        self.assertEqual(list(vs), [20.0, 20.0, 20.5, 19.5])

    def test_stopgo_csv_missing_row_or_wrong_header_is_refused(self):
        case = small_case(vehicles=1, steps=1)
        missing = self.write("t,vehicle,kind,x,v,a,spacing,gap\n0,0,leader,100,20,0,,\n", ".csv")
        with self.assertRaises(compare.InputError):
            compare.read_stopgo_csv(missing, case)
        header = self.write("t,id,x,v\n0,0,100,20\n", ".csv")
        with self.assertRaises(compare.InputError):
            compare.read_stopgo_csv(header, case)

    def test_fcd_is_read_relative_to_the_leader_start_and_off_grid_time_refused(self):
        case = small_case(vehicles=1, steps=1)
        body = ('<fcd-export><timestep time="0.00"><vehicle id="0" pos="1000" speed="20" '
                'lane="road_0"/><vehicle id="1" pos="970.5" speed="20" lane="road_0"/>'
                '</timestep><timestep time="%s"><vehicle id="0" pos="1002" speed="20.1" '
                'lane="road_0"/><vehicle id="1" pos="972.5" speed="20" lane="road_0"/>'
                '</timestep></fcd-export>')
        xs, vs = compare.read_fcd(self.write(body % "0.10", ".xml"), case)
        self.assertEqual(list(xs), [0.0, -29.5, 2.0, -27.5])
        self.assertEqual(list(vs), [20.0, 20.0, 20.1, 20.0])
        with self.assertRaises(compare.InputError):
            compare.read_fcd(self.write(body % "0.15", ".xml"), case)


class Differences(unittest.TestCase):
    def test_largest_differences_and_where(self):
        case = small_case(vehicles=2, steps=1)
        a = ([0.0, -30.0, -60.0, 2.0, -28.0, -58.0], [20.0] * 6)
        b = ([0.0, -30.0, -60.0, 2.0, -28.25, -58.0], [20.0, 20.0, 20.0, 20.0, 20.5, 20.0])
        d = compare.differences(case, a, b, first=2)
        self.assertEqual(d["v"], {"max": 0.5, "vehicle": 1, "t_s": 0.1})
        # Vehicle 1 moved 0.25 m back: its gap grows by 0.25, vehicle 2's shrinks by 0.25.
        self.assertEqual(d["gap"]["max"], 0.25)
        self.assertEqual(d["x"]["max"], 0.25)
        self.assertEqual([p["gap"] for p in d["per_vehicle"]], [0.0, 0.25, 0.25])

    def test_update_rule_effect_is_first_order_in_dt(self):
        # Both rules converge to the same ODE at first order: their difference halves with dt.
        base = small_case(vehicles=3, steps=300)
        diffs = []
        for dt in (0.1, 0.05):
            case = dict(base, dt_s=dt, steps=int(round(30.0 / dt)))
            d = compare.differences(case, replica.simulate(case, "semi-implicit"),
                                    replica.simulate(case, "euler"), first=0)
            diffs.append(d["v"]["max"])
        self.assertAlmostEqual(diffs[0] / diffs[1], 2.0, delta=0.1)


if __name__ == "__main__":
    unittest.main()
