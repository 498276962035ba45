//! raps' conventional van against NREL FASTSim 3.1 (docs/validation-fastsim.md): the committed
//! FASTSim numbers (`tests/data/fastsim/fastsim_3.1.0.csv`, written by
//! `scripts/compare-fastsim.py`) against raps' own, recomputed here for the same bodies and
//! cycles with no service load, so this test needs no Python.
//!
//! What is held, and how tightly (each bound with its reason; a failure names the quantity,
//! both values and the bound):
//! - **Road load** (positive tractive energy at the wheels, aero and rolling work): the same
//!   equations on the same time grid (docs/model.md §1, §4; FASTSim's `set_pwr_tractive`),
//!   with FASTSim's air density and gravity put into raps: relative [`ROAD_TOLERANCE`].
//! - **Driveline loss in traction**: both tools charge `(1/η − 1)` of the traction energy,
//!   each with its own η (FASTSim 0.95, raps η_T·η_F): the ratio of the two losses is the
//!   ratio of the two `(1/η − 1)` to [`ROAD_TOLERANCE`].
//! - **Fuel of the anchored presets**: two models, each off the EPA values of the label by
//!   its own amount: raps by at most [`DRIVE_TOLERANCE`] (`tests/it/presets.rs`), the
//!   FASTSim van by what its EPA rows in the reference say. So on UDDS and HWFET they may
//!   differ by the sum of the two; on NYCC (no label) by raps' tolerance plus the larger of
//!   the van's two FASTSim gaps. Idle does not depend on the mass, so raps/FASTSim must lie
//!   within [`IDLE_TOLERANCE`] of the DOE anchor's ratio to FASTSim's idle.
//! - **The thesis' van** (`gmc_savana_2500`) has no anchors and keeps the thesis' engine (its
//!   numbers are pinned elsewhere): held to issue 15's finding, that it drives thirstier than
//!   FASTSim on UDDS and HWFET (the thesis' 20 N·m engine resistance, η 0.873) and idles
//!   leaner.

use raps::calib::anchors::{DRIVE_TOLERANCE, IDLE_TOLERANCE};
use raps::cycle::{self, DriveCycle, ServiceLoad};
use raps::params::{ParamSources, Params};
use raps::sim::Case;
use std::collections::BTreeMap;

/// Road-load energies: the same physics, the reference written to 10 significant digits.
const ROAD_TOLERANCE: f64 = 1e-6;
const REFERENCE: &str = include_str!("../data/fastsim/fastsim_3.1.0.csv");
/// Seconds of the simulated idle (as the script's 600 s idle trace).
const IDLE_S: usize = 600;
const THESIS_VAN: &str = "gmc_savana_2500";

/// (preset, cycle, quantity) → FASTSim's value.
fn reference() -> BTreeMap<(String, String, String), f64> {
    let mut m = BTreeMap::new();
    let mut lines = REFERENCE.lines().filter(|l| !l.starts_with('#'));
    assert_eq!(
        lines.next(),
        Some("preset,cycle,quantity,unit,fastsim"),
        "the reference's header"
    );
    for (i, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 5, "reference row {}: {line}", i + 1);
        let v: f64 = f[4]
            .parse()
            .unwrap_or_else(|e| panic!("reference row {}: {}: {e}", i + 1, f[4]));
        m.insert((f[0].into(), f[1].into(), f[2].into()), v);
    }
    m
}

/// raps' numbers for one preset on one cycle, in the reference's units.
struct Raps {
    fuel_l_per_100km: f64,
    idle_l_per_h: f64,
    wheel_traction_kwh: f64,
    aero_kwh: f64,
    rolling_kwh: f64,
    driveline_traction_loss_kwh: f64,
}

fn raps_run(p: &Params, c: DriveCycle) -> Raps {
    let km = c.distance_km();
    let seconds = c.duration_s();
    let case = Case::new(p.clone(), c, ServiceLoad::load("none").unwrap()).unwrap();
    let (conv, l) = (&case.conventional, &case.conventional.ledger);
    let dl = &p.vehicle.driveline;
    let eta = dl.transmission_efficiency * dl.final_drive_efficiency;
    Raps {
        fuel_l_per_100km: if km > 0.0 {
            conv.fuel_l / km * 100.0
        } else {
            f64::NAN
        },
        idle_l_per_h: conv.fuel_l * 3600.0 / seconds,
        wheel_traction_kwh: l.wheel_traction_j / 3.6e6,
        aero_kwh: l.aero_j / 3.6e6,
        rolling_kwh: l.rolling_j / 3.6e6,
        // The ledger's loss less its braking side, (1 − η)·wheel braking (docs/model.md §16).
        driveline_traction_loss_kwh: (l.driveline_loss_j - (1.0 - eta) * l.wheel_braking_j) / 3.6e6,
    }
}

/// Fails unless `lo ≤ raps/fastsim ≤ hi`, naming the quantity, both values and the bound.
fn check_ratio(
    bad: &mut Vec<String>,
    what: &str,
    fastsim: f64,
    raps: f64,
    (lo, hi): (f64, f64),
    why: &str,
) {
    let r = raps / fastsim;
    if !(lo..=hi).contains(&r) {
        bad.push(format!(
            "{what}: raps {raps:.6} against FASTSim {fastsim:.6} (raps/FASTSim {r:.4}), \
outside [{lo:.6}, {hi:.6}]: {why}"
        ));
    }
}

#[test]
fn raps_agrees_with_fastsim_3_1_within_the_documented_bounds() {
    let r = reference();
    let get = |p: &str, c: &str, q: &str| -> f64 {
        *r.get(&(p.into(), c.into(), q.into()))
            .unwrap_or_else(|| panic!("the reference has no {p} {c} {q}"))
    };
    let presets: Vec<String> = {
        let mut v: Vec<String> = r.keys().map(|k| k.0.clone()).collect();
        v.dedup();
        v
    };
    assert!(presets.len() >= 4, "{presets:?}");
    assert!(presets.iter().any(|p| p == THESIS_VAN));
    let mut bad = Vec::new();
    for preset in &presets {
        let mut p = Params::load(&ParamSources {
            vehicle: Some(preset.clone()),
            ..ParamSources::default()
        })
        .unwrap();
        // The reference's vehicle is the preset's body: a preset changed since the reference
        // was written needs the script run again.
        let body = &mut p.vehicle.body;
        let mass = body.vehicle_mass_kg + body.cargo_mass_kg;
        assert_eq!(
            mass,
            get(preset, "setup", "mass"),
            "{preset}: the reference's mass is stale: run scripts/compare-fastsim.py"
        );
        body.air_density_kgpm3 = get(preset, "setup", "air_density");
        body.gravity_mps2 = get(preset, "setup", "gravity");
        let eta_fs = get(preset, "setup", "driveline_efficiency");
        let dl = &p.vehicle.driveline;
        let eta = dl.transmission_efficiency * dl.final_drive_efficiency;
        let anchors = p.vehicle.anchors.clone();
        // raps against EPA may be off by DRIVE_TOLERANCE; the FASTSim van by its EPA rows.
        let fs_epa_gap = |c: &str| -> Option<f64> {
            let a = anchors.as_ref()?;
            let epa = match c {
                "udds" => a.udds_l_per_100km(),
                _ => a.hwfet_l_per_100km(),
            };
            Some((get(preset, c, "fuel_epa_test") / epa - 1.0).abs())
        };
        for c in ["udds", "hwfet", "nycc"] {
            let rp = raps_run(&p, cycle::load(c).unwrap());
            let what = |q: &str| format!("{preset} {c} {q}");
            let tight = (1.0 - ROAD_TOLERANCE, 1.0 + ROAD_TOLERANCE);
            for (q, v) in [
                ("wheel_traction", rp.wheel_traction_kwh),
                ("aero", rp.aero_kwh),
                ("rolling", rp.rolling_kwh),
            ] {
                check_ratio(
                    &mut bad,
                    &format!("{} (kWh)", what(q)),
                    get(preset, c, q),
                    v,
                    tight,
                    "the same road-load equations on the same time grid",
                );
            }
            let law = (1.0 / eta - 1.0) / (1.0 / eta_fs - 1.0);
            check_ratio(
                &mut bad,
                &format!("{} (kWh)", what("driveline_loss")),
                get(preset, c, "driveline_loss"),
                rp.driveline_traction_loss_kwh,
                (law * tight.0, law * tight.1),
                &format!("(1/η − 1) of the traction energy, η {eta:.4} against FASTSim's {eta_fs}"),
            );
            let fs = get(preset, c, "fuel");
            let q = format!("{} (L/100 km)", what("fuel"));
            if preset == THESIS_VAN {
                if c != "nycc" {
                    check_ratio(
                        &mut bad,
                        &q,
                        fs,
                        rp.fuel_l_per_100km,
                        (1.0, f64::INFINITY),
                        "the thesis' engine drives thirstier than FASTSim (issue 15: T_R 20 N·m, η 0.873)",
                    );
                }
                continue;
            }
            let gap = match c {
                "nycc" => fs_epa_gap("udds")
                    .zip(fs_epa_gap("hwfet"))
                    .map(|(u, h)| u.max(h)),
                c => fs_epa_gap(c),
            }
            .expect("anchored presets have EPA rows");
            let tol = DRIVE_TOLERANCE + gap;
            check_ratio(
                &mut bad,
                &q,
                fs,
                rp.fuel_l_per_100km,
                (1.0 - tol, 1.0 + tol),
                &format!(
                    "raps within {DRIVE_TOLERANCE} of EPA plus the FASTSim van's {gap:.3} from EPA"
                ),
            );
        }
        let idle = raps_run(&p, DriveCycle::idle(IDLE_S)).idle_l_per_h;
        let fs = get(preset, "idle", "idle");
        let q = format!("{preset} idle (L/h)");
        match &anchors {
            Some(a) => {
                let expected = a.idle_l_per_h / fs;
                check_ratio(
                    &mut bad,
                    &q,
                    fs,
                    idle,
                    (
                        expected * (1.0 - IDLE_TOLERANCE),
                        expected * (1.0 + IDLE_TOLERANCE),
                    ),
                    &format!(
                        "raps within {IDLE_TOLERANCE} of the DOE anchor {} L/h, FASTSim's idle \
fuel the Pacifica's scaled by displacement",
                        a.idle_l_per_h
                    ),
                );
            }
            None => check_ratio(
                &mut bad,
                &q,
                fs,
                idle,
                (0.0, 1.0),
                "the thesis' engine idles leaner than FASTSim (issue 15)",
            ),
        }
    }
    assert!(bad.is_empty(), "against FASTSim 3.1.0:\n{}", bad.join("\n"));
}

#[test]
fn the_reference_names_its_version_and_command() {
    let head: Vec<&str> = REFERENCE
        .lines()
        .take_while(|l| l.starts_with('#'))
        .collect();
    let head = head.join("\n");
    assert!(head.contains("FASTSim 3.1.0"), "{head}");
    assert!(head.contains("scripts/compare-fastsim.py"), "{head}");
}
