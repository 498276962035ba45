#!/usr/bin/env python3
"""Compare raps' conventional van with NREL FASTSim 3.1 on the same bodies and cycles.

For each gasoline van preset of raps, a FASTSim 3.1 conventional vehicle is built from the
FASTSim resource `2026_Chrysler_Pacifica_Select.yaml` (a calibrated 3.6 L V6; FASTSim's
engine model is an efficiency-against-load-fraction map with an idle fuel floor) with raps'
body put in: the total mass (vehicle + cargo), C_D, frontal area, C_RR, wheel radius and the
rotating-mass equivalent as wheel inertia (n·I/r² = M_rot), and the engine sized to the
preset: its rated power (the peak of T_max·ω) and the Pacifica's idle fuel scaled by
displacement. The FASTSim start-stop controller is replaced by its normal one (the engine
runs the whole cycle, as raps' conventional van does); FASTSim's own transmission efficiency
(0.95), DFCO rule and efficiency map are kept. The accessory load is raps' P_acc where the
preset gives one, else FASTSim's 700 W.

Both tools run the warm cycles UDDS, HWFET, NYCC (the stop-heavy one: 35 % idle) and 600 s of
idle, with no service load. raps runs through its command line, `raps simulate --json
--service none` (conventional van and its energy ledger). Fuel litres on both sides use
raps' gasoline, 43.4 MJ/kg × 0.745 kg/L (FASTSim reports fuel energy).

Writes out/fastsim/compare.csv and out/fastsim/compare.md (every quantity, both tools) and,
with --reference FILE, the FASTSim numbers alone in the format of
tests/data/fastsim/fastsim_3.1.0.csv, which tests/it/fastsim_reference.rs reads.

Usage (FASTSim 3.1.0 from PyPI in a virtual environment):
    python3 -m venv /work/fsvenv && /work/fsvenv/bin/pip install fastsim==3.1.0
    cargo build --release
    /work/fsvenv/bin/python scripts/compare-fastsim.py [--raps PATH] [--out DIR]
        [--reference tests/data/fastsim/fastsim_3.1.0.csv]
"""

import argparse
import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import fastsim as fsim

ROOT = Path(__file__).resolve().parent.parent
PRESETS = ["ford_transit_connect", "ford_transit_250", "chevrolet_express_1500", "gmc_savana_2500"]
CYCLES = ["udds", "hwfet", "nycc"]
IDLE_S = 600
TEMPLATE = "2026_Chrysler_Pacifica_Select.yaml"
TEMPLATE_DISPLACEMENT_L = 3.6  # the Pacifica's 3.6 L Pentastar V6
FASTSIM_DEFAULT_AUX_W = 700.0  # the template's pwr_aux_base_watts
GASOLINE_J_PER_L = 43.4e6 * 0.745  # raps' gasoline (docs/model.md §13)

# (quantity, unit, description) in the order of the tables.
QUANTITIES = [
    ("fuel", "L/100 km", "fuel per distance"),
    ("idle", "L/h", "warm idle fuel, no service load"),
    ("wheel_traction", "kWh", "positive tractive energy at the wheels, Σ max(F·v̄, 0)·dt"),
    ("aero", "kWh", "aerodynamic drag work"),
    ("rolling", "kWh", "rolling-resistance work"),
    ("driveline_loss", "kWh", "driveline loss in traction, (1/η − 1)·traction"),
    ("accessory", "kWh", "accessory work the engine delivers (raps: T_R·ω + P_acc)"),
    ("brake_work", "kWh", "engine brake work (fuelled steps)"),
    ("engine_loss", "kWh", "fuel energy − brake work"),
    ("fuel_energy", "kWh", "fuel energy"),
]


def epa_l_per_100km(label_mpg, kind):
    """The unadjusted test value of an EPA label (docs/model.md §6: 40 CFR 600.210-08)."""
    if kind == "city":
        mpg = 1.1805 / (1 / label_mpg - 0.003259)
    else:
        mpg = 1.3466 / (1 / label_mpg - 0.001376)
    return 100 * 3.785411784 / (1.609344 * mpg)


def raps_json(raps, args):
    out = subprocess.run([raps, *args], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def rated_power_w(engine):
    """Peak of T_max(ω)·ω over the full-load curve's breakpoints (linear between them, so the
    peak of a piecewise-quadratic: checked at 100 points per interval)."""
    rpm, nm = engine["max_torque_rpm"], engine["max_torque_nm"]
    best = 0.0
    for i in range(len(rpm) - 1):
        for j in range(101):
            x = rpm[i] + (rpm[i + 1] - rpm[i]) * j / 100
            t = nm[i] + (nm[i + 1] - nm[i]) * j / 100
            best = max(best, t * x * math.pi / 30)
    return best


def fastsim_vehicle(preset, params):
    body, eng = params["vehicle"]["body"], params["vehicle"]["engine"]
    v = fsim.Vehicle.from_resource(TEMPLATE)
    v.use_normal_controller()
    d = v.to_dict()
    d["name"] = f"raps {preset} body on the FASTSim {TEMPLATE} powertrain"
    conv = d["pt_type"]["Conv"]
    fc = conv["fc"]
    p_max = rated_power_w(eng)
    scale = p_max / fc["pwr_out_max_watts"]
    fc["pwr_out_max_watts"] = p_max
    fc["pwr_out_max_init_watts"] *= scale
    fc["pwr_idle_fuel_watts"] *= eng["displacement_l"] / TEMPLATE_DISPLACEMENT_L
    ch = d["chassis"]
    ch["drag_coef"] = body["drag_coefficient"]
    ch["frontal_area_square_meters"] = body["frontal_area_m2"]
    ch["wheel_rr_coef"] = body["rolling_resistance"]
    ch["wheel_radius_meters"] = body["wheel_radius_m"]
    n = ch["num_wheels"]
    ch["wheel_inertia_kilogram_square_meters"] = (
        body["rotating_mass_kg"] * body["wheel_radius_m"] ** 2 / n
    )
    d["mass_kilograms"] = body["vehicle_mass_kg"] + body["cargo_mass_kg"]
    p_acc = eng.get("accessory_power_w", 0.0)
    d["pwr_aux_base_watts"] = p_acc if p_acc > 0 else FASTSIM_DEFAULT_AUX_W
    return fsim.Vehicle.from_dict(d), {
        "rated_power_kw": p_max / 1e3,
        "idle_fuel_kw": fc["pwr_idle_fuel_watts"] / 1e3,
        "aux_w": d["pwr_aux_base_watts"],
        "transmission_efficiency": conv["transmission"]["eff_interp"],
        "mass_kg": d["mass_kilograms"],
    }


def read_trace(path):
    t, v = [], []
    with open(path) as f:
        for row in csv.DictReader(f):
            t.append(float(row["time_s"]))
            v.append(float(row["speed_mps"]))
    return t, v


def fastsim_cycle(time_s, speed_mps):
    base = fsim.Cycle.from_resource("udds.csv").to_dict()
    n = len(time_s)
    d = {
        "time_seconds": list(time_s),
        "speed_meters_per_second": list(speed_mps),
        "init_elev_meters": base["init_elev_meters"],
    }
    for key in ("grade", "pwr_max_chrg_watts", "pwr_solar_load_watts"):
        d[key] = [0.0] * n
    d["elev_meters"] = [base["init_elev_meters"]] * n
    d["temp_amb_air_kelvin"] = [base["temp_amb_air_kelvin"][0]] * n
    return fsim.Cycle.from_dict(d)


def run_fastsim(veh, time_s, speed_mps):
    sd = fsim.SimDrive(veh, fastsim_cycle(time_s, speed_mps))
    sd.walk()
    df = sd.to_dataframe()
    h = "veh.history."
    fc = "veh.pt_type.Conv.fc.history."
    tr = "veh.pt_type.Conv.transmission.history."
    dt = [time_s[k] - time_s[k - 1] for k in range(1, len(time_s))]
    p_trac = list(df[h + "pwr_tractive_watts"])[1:]
    last = lambda col: float(df[col].iloc[-1])
    kwh = lambda j: j / 3.6e6
    brake = last(fc + "energy_prop_joules") + last(fc + "energy_aux_joules")
    fuel = last(fc + "energy_fuel_joules")
    # The air density and gravity FASTSim's road load used, from its own drag and rolling
    # work (its history reports 1.2 kg/m³, but the drag term calls Air::get_density(None,
    # None): 22 °C at 180 m).
    v_mean = [(speed_mps[k] + speed_mps[k - 1]) / 2 for k in range(1, len(time_s))]
    ch = veh.to_dict()["chassis"]
    cubes = sum(x**3 * t for x, t in zip(v_mean, dt))
    dist = sum(x * t for x, t in zip(v_mean, dt))
    mass = veh.to_dict()["mass_kilograms"]
    return {
        "distance_km": last(h + "dist_meters") / 1e3,
        "cyc_met": bool(df[h + "cyc_met_overall"].iloc[-1]),
        "air_density": last(h + "energy_drag_joules")
        / (0.5 * ch["drag_coef"] * ch["frontal_area_square_meters"] * cubes) if cubes else None,
        "gravity": last(h + "energy_rr_joules") / (mass * ch["wheel_rr_coef"] * dist)
        if dist else None,
        "fuel_l": fuel / GASOLINE_J_PER_L,
        "wheel_traction": kwh(sum(max(p, 0.0) * t for p, t in zip(p_trac, dt))),
        "aero": kwh(last(h + "energy_drag_joules")),
        "rolling": kwh(last(h + "energy_rr_joules")),
        "driveline_loss": kwh(last(tr + "energy_loss_joules")),
        "accessory": kwh(last(fc + "energy_aux_joules")),
        "brake_work": kwh(brake),
        "engine_loss": kwh(fuel - brake),
        "fuel_energy": kwh(fuel),
    }


def run_raps(raps, preset, cycle_arg, params, sets):
    args = ["simulate", "--vehicle", preset, "--cycle", cycle_arg, "--service", "none", "--json"]
    for path, value in sets.items():
        args += ["--set", f"{path}={value!r}"]
    doc = raps_json(raps, args)
    conv = doc["conventional"]
    led = conv["ledger"]
    kwh = lambda j: j / 3.6e6
    dl = params["vehicle"]["driveline"]
    eta = dl["transmission_efficiency"] * dl["final_drive_efficiency"]
    return {
        "distance_km": doc["cycle"]["distance_km"],
        "fuel_l": conv["fuel_l_per_day"],
        "wheel_traction": kwh(led["wheel_traction_j"]),
        "aero": kwh(led["aero_j"]),
        "rolling": kwh(led["rolling_j"]),
        # The ledger's driveline loss less its braking side, (1 − η)·wheel braking.
        "driveline_loss": kwh(led["driveline_loss_j"] - (1.0 - eta) * led["wheel_braking_j"]),
        "accessory": kwh(led["engine_resistance_j"]),
        "brake_work": kwh(led["brake_work_j"]),
        "engine_loss": kwh(led["fuel_j"] - led["brake_work_j"]),
        "fuel_energy": kwh(led["fuel_j"]),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    target = os.environ.get("CARGO_TARGET_DIR", str(ROOT / "target"))
    ap.add_argument("--raps", default=str(Path(target) / "release" / "raps"))
    ap.add_argument("--out", default=str(ROOT / "out" / "fastsim"))
    ap.add_argument("--reference", help="also write the FASTSim numbers to this CSV")
    a = ap.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    fs_version = fsim.__version__
    raps_version = subprocess.run([a.raps, "--version"], capture_output=True,
                                  text=True).stdout.strip()

    # The cycles: raps' shipped traces for both tools; FASTSim's own UDDS and HWFET checked
    # against them sample for sample.
    traces = {c: read_trace(ROOT / "cycles" / f"{c}.csv") for c in CYCLES}
    trace_notes = []
    for c in ("udds", "hwfet"):
        own = fsim.Cycle.from_resource(f"{c}.csv").to_dict()
        t, v = traces[c]
        diff = max(abs(x - y) for x, y in zip(own["speed_meters_per_second"], v))
        # FASTSim stores its speeds rounded (to 1e-3 m/s or so); raps' are the EPA's
        # 0.1 mph grid × 0.44704 exactly. Both tools run raps' traces.
        if len(own["speed_meters_per_second"]) != len(v) or diff > 1e-3:
            sys.exit(f"FASTSim's {c}.csv differs from cycles/{c}.csv (max {diff} m/s)")
        trace_notes.append(f"FASTSim's bundled {c}.csv is raps' cycles/{c}.csv to {diff:.1e} m/s")
    idle_csv = out / f"idle_{IDLE_S}s.csv"
    with open(idle_csv, "w") as f:
        f.write("time_s,speed_mps\n" + "".join(f"{k},0\n" for k in range(IDLE_S + 1)))
    traces["idle"] = ([float(k) for k in range(IDLE_S + 1)], [0.0] * (IDLE_S + 1))

    rows, setup = [], []
    for preset in PRESETS:
        params = raps_json(a.raps, ["params", "--vehicle", preset])
        veh, info = fastsim_vehicle(preset, params)
        setup.append((preset, params, info))
        # raps runs with FASTSim's air density and gravity (from its UDDS road load), so that
        # the road loads are the same and the fuel difference is the powertrain's.
        first = run_fastsim(veh, *traces["udds"])
        rho, g = first["air_density"], first["gravity"]
        info["air_density"], info["gravity"] = rho, g
        rows.append((preset, "setup", "mass", "kg", info["mass_kg"], info["mass_kg"]))
        rows.append((preset, "setup", "air_density", "kg/m3", rho,
                     params["vehicle"]["body"]["air_density_kgpm3"]))
        rows.append((preset, "setup", "gravity", "m/s2", g,
                     params["vehicle"]["body"]["gravity_mps2"]))
        dl = params["vehicle"]["driveline"]
        rows.append((preset, "setup", "driveline_efficiency", "", info["transmission_efficiency"],
                     dl["transmission_efficiency"] * dl["final_drive_efficiency"]))
        for c in CYCLES + ["idle"]:
            t, v = traces[c]
            fs = run_fastsim(veh, t, v)
            for key, ref in (("air_density", rho), ("gravity", g)):
                if fs[key] is not None and abs(fs[key] / ref - 1) > 1e-9:
                    sys.exit(f"FASTSim's {key} on {c} is {fs[key]}, on udds {ref}")
            if not fs["cyc_met"]:
                print(f"note: FASTSim did not meet the trace of {c} with {preset}",
                      file=sys.stderr)
            sets = {"vehicle.body.air_density_kgpm3": rho, "vehicle.body.gravity_mps2": g}
            rp = run_raps(a.raps, preset, str(idle_csv) if c == "idle" else c, params, sets)
            for q, unit, _ in QUANTITIES:
                if c == "idle":
                    if q != "idle":
                        continue
                    pair = (fs["fuel_l"] * 3600 / IDLE_S, rp["fuel_l"] * 3600 / IDLE_S)
                elif q == "idle":
                    continue
                elif q == "fuel":
                    pair = (fs["fuel_l"] / fs["distance_km"] * 100,
                            rp["fuel_l"] / rp["distance_km"] * 100)
                else:
                    pair = (fs[q], rp[q])
                rows.append((preset, c, q, unit, pair[0], pair[1]))
        # Both tools against the EPA anchors, each with its own air and gravity, at the
        # anchors' test vehicle (docs/model.md §6: curb weight + 136 kg, a labelled
        # sibling's mass and frontal area where the anchors give them).
        anchors = params["vehicle"].get("anchors")
        if anchors:
            test = json.loads(json.dumps(params))
            tb, body = test["vehicle"]["body"], params["vehicle"]["body"]
            sets = {"vehicle.body.cargo_mass_kg": anchors["test_cargo_kg"]}
            tb["cargo_mass_kg"] = anchors["test_cargo_kg"]
            for key, field in (("test_vehicle_mass_kg", "vehicle_mass_kg"),
                               ("test_frontal_area_m2", "frontal_area_m2")):
                if anchors.get(key):
                    tb[field] = anchors[key]
                    sets[f"vehicle.body.{field}"] = anchors[key]
            tveh, _ = fastsim_vehicle(preset, test)
            for c, published in (("udds", epa_l_per_100km(anchors["city_label_mpg"], "city")),
                                 ("hwfet", epa_l_per_100km(anchors["highway_label_mpg"],
                                                           "highway"))):
                fs = run_fastsim(tveh, *traces[c])
                rp = run_raps(a.raps, preset, c, params, sets)
                rows.append((preset, c, "fuel_epa_test", "L/100 km",
                             fs["fuel_l"] / fs["distance_km"] * 100,
                             rp["fuel_l"] / rp["distance_km"] * 100, published))

    rows = [r if len(r) == 7 else (*r, None) for r in rows]
    with open(out / "compare.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["preset", "cycle", "quantity", "unit", "fastsim", "raps", "raps_vs_fastsim",
                    "published"])
        for p, c, q, u, fs, rp, pub in rows:
            w.writerow([p, c, q, u, f"{fs:.6g}", f"{rp:.6g}", f"{rp / fs - 1:+.4f}" if fs else "",
                        "" if pub is None else f"{pub:.6g}"])
    with open(out / "compare.md", "w") as f:
        f.write(f"FASTSim {fs_version} against {raps_version}, no service load, warm start. "
                + "; ".join(trace_notes) + ".\n\n")
        f.write("| preset | FASTSim vehicle: rated power, idle fuel power, aux, η_driveline | "
                "raps η_T·η_F |\n|---|---|---|\n")
        for preset, params, info in setup:
            dl = params["vehicle"]["driveline"]
            f.write(f"| `{preset}` | {info['rated_power_kw']:.0f} kW, {info['idle_fuel_kw']:.2f} kW, "
                    f"{info['aux_w']:.0f} W, {info['transmission_efficiency']} | "
                    f"{dl['transmission_efficiency'] * dl['final_drive_efficiency']:.3f} |\n")
        get = {(p, c, q): (fs, rp, pub) for p, c, q, _, fs, rp, pub in rows}
        f.write("\nAt the preset's own mass (300 kg cargo) with FASTSim's air density and "
                "gravity in raps: fuel L/100 km (idle L/h), energy kWh.\n\n"
                "| preset | cycle | fuel FASTSim | fuel raps | Δ | wheel traction FASTSim / raps "
                "| driveline loss FASTSim / raps | accessories FASTSim / raps "
                "| engine loss FASTSim / raps |\n|---|---|---|---|---|---|---|---|---|\n")
        pct = lambda x, y: f"{100 * (y / x - 1):+.1f} %"
        pair = lambda k: f"{get[k][0]:.3f} / {get[k][1]:.3f}"
        for preset in PRESETS:
            for c in CYCLES:
                fs, rp, _ = get[(preset, c, "fuel")]
                f.write(f"| `{preset}` | {c} | {fs:.2f} | {rp:.2f} | {pct(fs, rp)} | "
                        + " | ".join(pair((preset, c, q)) for q in
                                     ("wheel_traction", "driveline_loss", "accessory",
                                      "engine_loss")) + " |\n")
            fs, rp, _ = get[(preset, "idle", "idle")]
            f.write(f"| `{preset}` | idle (L/h) | {fs:.3f} | {rp:.3f} | {pct(fs, rp)} "
                    "| — | — | — | — |\n")
        f.write("\nAgainst the EPA anchors (unadjusted FTP and HFET values of the label, "
                "docs/model.md §6) at the anchors' test vehicle, each tool with its own air and "
                "gravity, L/100 km:\n\n| preset | cycle | EPA | FASTSim | raps |\n"
                "|---|---|---|---|---|\n")
        for p, c, q, _, fs, rp, pub in rows:
            if q == "fuel_epa_test":
                f.write(f"| `{p}` | {c} | {pub:.2f} | {fs:.2f} ({pct(pub, fs)}) | "
                        f"{rp:.2f} ({pct(pub, rp)}) |\n")
        f.write("\nEvery quantity:\n\n| preset | cycle | quantity | unit | FASTSim | raps "
                "| raps vs FASTSim |\n|---|---|---|---|---|---|---|\n")
        for p, c, q, u, fs, rp, _ in rows:
            f.write(f"| `{p}` | {c} | {q} | {u} | {fs:.4g} | {rp:.4g} | "
                    f"{pct(fs, rp) if fs else '—'} |\n")
    if a.reference:
        with open(a.reference, "w", newline="") as f:
            f.write(f"# NREL FASTSim {fs_version} (PyPI fastsim=={fs_version}): raps' van bodies "
                    f"on the {TEMPLATE} powertrain,\n")
            f.write("# warm, no service load, fuel litres at 43.4 MJ/kg x 0.745 kg/L. Written by\n")
            f.write("#   /work/fsvenv/bin/python scripts/compare-fastsim.py "
                    "--reference tests/data/fastsim/fastsim_3.1.0.csv\n")
            f.write("# (docs/validation-fastsim.md); read by tests/it/fastsim_reference.rs.\n")
            w = csv.writer(f)
            w.writerow(["preset", "cycle", "quantity", "unit", "fastsim"])
            for p, c, q, u, fs, _, _ in rows:
                w.writerow([p, c, q, u, f"{fs:.10g}"])
    print(open(out / "compare.md").read())


if __name__ == "__main__":
    main()
