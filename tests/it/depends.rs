//! What the conclusion depends on: each factor changes exactly the parameters it names (and
//! nothing else), the chain's thesis-like steps give the thesis-like preset exactly, the
//! study's scenarios carry those changes, the thinned search finds the grid optimum on the
//! default, and the thesis-like section's fuels are those the model computes.

use raps::cycle::{self, ServiceLoad};
use raps::params::Params;
use raps::sim::Case;
use raps::study::depends::{
    self, CHAIN, Factor, Kind, References, THESIS_LIKE_STEPS, changes, thesis_like_params,
    with_factors,
};
use raps::vehicle::{ServiceDrive, ServiceDriveKind};
use std::collections::BTreeSet;

fn paths(f: Factor) -> BTreeSet<String> {
    f.paths().iter().map(|p| p.to_string()).collect()
}

#[test]
fn each_factor_changes_exactly_its_own_parameters() {
    let base = Params::defaults();
    let refs = References::load().unwrap();
    let all = Factor::one_at_a_time();
    for f in &all {
        let p = with_factors(&base, &refs, &[*f]);
        raps::params::validate::vehicle(&p.vehicle).unwrap();
        let changed: BTreeSet<String> = changes(&base, &p).into_iter().map(|c| c.path).collect();
        assert!(!changed.is_empty(), "{f:?} changes nothing");
        assert_eq!(changed, paths(*f), "{f:?}");
    }
    // Different assumptions touch different parameters (the stop delays share theirs; the
    // anchored engine replaces the engine as a whole, so it shares the thesis-like engine's;
    // the three reefer drives are three settings of the same `[service_drive]`).
    for (i, a) in all.iter().enumerate() {
        for b in &all[i + 1..] {
            let whole_engine = [*a, *b].contains(&Factor::AnchoredEngine);
            let reefer = a.is_reefer_drive() && b.is_reefer_drive();
            if a.name() != b.name() && !whole_engine && !reefer {
                assert!(paths(*a).is_disjoint(&paths(*b)), "{a:?} and {b:?} overlap");
            }
        }
    }
}

#[test]
fn the_thesis_like_steps_of_the_chain_are_the_thesis_like_preset() {
    let base = Params::defaults();
    let refs = References::load().unwrap();
    let tl = refs.thesis_like.clone();
    let p = with_factors(&base, &refs, &CHAIN[..THESIS_LIKE_STEPS]);
    assert_eq!(
        changes(&p, &tl),
        Vec::new(),
        "the chain misses a preset parameter"
    );
    // The preset differs from the default in those factors' parameters only.
    let covered: BTreeSet<String> = CHAIN[..THESIS_LIKE_STEPS]
        .iter()
        .flat_map(|f| paths(*f))
        .collect();
    let changed: BTreeSet<String> = changes(&base, &tl).into_iter().map(|c| c.path).collect();
    assert_eq!(changed, covered);
}

#[test]
fn changes_name_catalogue_entries_and_ignore_the_preset_name() {
    let base = Params::defaults();
    let mut p = base.clone();
    p.vehicle.name = "other".into();
    p.banks.bank[2].price_money += 1.0;
    let c = changes(&base, &p);
    assert_eq!(c.len(), 1, "{c:?}");
    assert_eq!(c[0].path, "banks.bank.EV12_8DA_A.price_money");
}

#[test]
fn the_study_decomposes_each_covered_day() {
    let (s, _) = crate::study::default_study();
    let tl = thesis_like_params().unwrap();
    for c in &s.cycles {
        let d = c
            .depends
            .as_ref()
            .expect("the thesis covers both default days");
        // The default is the study's exhaustive optimum; the search finds it too.
        assert_eq!(d.default.best.design, c.banks[c.best_bank].best.design);
        assert!(
            d.check.costs.objective <= d.default.best.costs.objective * (1.0 + 1e-3),
            "{}: the search misses the grid optimum by more than 0.1 %: {} vs {}",
            c.cycle,
            d.check.costs.objective,
            d.default.best.costs.objective
        );
        assert_eq!(d.alone.len(), Factor::one_at_a_time().len());
        for sc in &d.alone {
            assert_eq!(sc.kind, Kind::Alone);
            assert_eq!(sc.factors.len(), 1);
            let changed: BTreeSet<String> = sc.changes.iter().map(|c| c.path.clone()).collect();
            assert_eq!(
                changed,
                paths(sc.factors[0]),
                "{}: {:?}",
                c.cycle,
                sc.factors
            );
            assert!(
                sc.best.feasible,
                "{}: {:?} has no feasible design",
                c.cycle, sc.factors
            );
        }
        assert_eq!(d.cumulative.len(), CHAIN.len());
        for (i, sc) in d.cumulative.iter().enumerate() {
            assert_eq!(sc.factors, CHAIN[..=i].to_vec());
            let changed: BTreeSet<String> = sc.changes.iter().map(|c| c.path.clone()).collect();
            let want: BTreeSet<String> = CHAIN[..=i].iter().flat_map(|f| paths(*f)).collect();
            assert_eq!(changed, want);
        }
        // The thesis-like step's conventional fuel is the preset's.
        let case = raps::sim::Case::new(
            tl.clone(),
            raps::cycle::load(&c.cycle).unwrap(),
            raps::cycle::ServiceLoad::default_reefer(),
        )
        .unwrap();
        assert_eq!(
            d.thesis_like().conventional_fuel_l,
            case.conventional.fuel_l
        );
        let t = c.thesis_like.as_ref().unwrap();
        assert_eq!(t.conventional_fuel_l.1, case.conventional.fuel_l);
        assert_eq!(t.conventional_fuel_l.0, c.conventional_fuel_l);
        // The other two baselines: the conventional van's fuel is the model's for that drive,
        // the default row (the thesis' van) is the study's own.
        for f in [Factor::AlternatorDrive, Factor::SeparateUnit] {
            let sc = d.alone.iter().find(|sc| sc.factors == [f]).unwrap();
            let p = with_factors(&Params::defaults(), &References::load().unwrap(), &[f]);
            let case = Case::new(
                p,
                cycle::load(&c.cycle).unwrap(),
                ServiceLoad::default_reefer(),
            )
            .unwrap();
            assert_eq!(sc.conventional_fuel_l, case.conventional.fuel_l, "{f:?}");
            assert!(
                sc.conventional_fuel_l > d.default.conventional_fuel_l,
                "{}: {f:?} burns {} L/day against the thesis belt's {}",
                c.cycle,
                sc.conventional_fuel_l,
                d.default.conventional_fuel_l
            );
            assert!(sc.idle_fuel_lph > d.default.idle_fuel_lph, "{f:?}");
        }
        assert_eq!(d.default.conventional_fuel_l, c.conventional_fuel_l);
    }
    let set = s.thesis_like.as_ref().unwrap();
    // The 4 fitted parameters and the reefer drive's kind (alternator).
    assert_eq!(set.changes.len(), 5);
    assert!(set.idle_lph_reefer.1 > set.idle_lph_reefer.0);
    assert_eq!(
        set.idle_lph_reefer.0,
        depends::idle_fuel_lph(&Params::defaults(), 1100.0).unwrap()
    );
}

#[test]
fn the_anchored_engine_is_the_anchored_presets_fit_on_the_thesis_van() {
    let base = Params::defaults();
    let refs = References::load().unwrap();
    assert!(refs.anchored.vehicle.anchors.is_some());
    let p = with_factors(&base, &refs, &[Factor::AnchoredEngine]);
    let (e, an) = (&p.vehicle.engine, &refs.anchored.vehicle.engine);
    assert_eq!(e.willans_e, an.willans_e);
    assert_eq!(e.gas_exchange_loss_bar, an.gas_exchange_loss_bar);
    assert_eq!(e.resist_torque_nm, an.resist_torque_nm);
    assert_eq!(e.accessory_power_w, an.accessory_power_w);
    assert_eq!(
        p.vehicle.driveline.transmission_efficiency,
        refs.anchored.vehicle.driveline.transmission_efficiency
    );
    // The thesis' 4.8 L V8 with that fit idles where DOE VTO Fact #861's line puts a 4.8 L
    // gasoline engine (0.16 gal/h at 2.0 L, 0.39 gal/h at 4.6 L), within the idle tolerance;
    // the thesis' own engine idles below it.
    let doe_lph = (0.16 + 0.23 * (4.8 - 2.0) / 2.6) * raps::vehicle::anchors::L_PER_GAL;
    let idle = depends::idle_fuel_lph(&p, 0.0).unwrap();
    let tol = raps::calib::anchors::IDLE_TOLERANCE;
    assert!(
        (idle / doe_lph - 1.0).abs() <= tol,
        "{idle} against {doe_lph}"
    );
    let thesis = depends::idle_fuel_lph(&base, 0.0).unwrap();
    assert!(thesis < idle, "{thesis} against {idle}");
}

#[test]
fn the_other_baselines_are_the_cited_drives_on_the_thesis_van() {
    let base = Params::defaults();
    let refs = References::load().unwrap();
    let alt = with_factors(&base, &refs, &[Factor::AlternatorDrive]);
    let unit = with_factors(&base, &refs, &[Factor::SeparateUnit]);
    assert_eq!(
        alt.vehicle.service_drive,
        ServiceDrive::cited(ServiceDriveKind::Alternator)
    );
    assert_eq!(alt.vehicle.service_drive.efficiency, 0.55 * 0.98);
    assert_eq!(
        unit.vehicle.service_drive,
        ServiceDrive::cited(ServiceDriveKind::SeparateUnit)
    );
    // Only the service drive changes: the thesis' van otherwise, bit for bit.
    let mut back = unit.clone();
    back.vehicle.service_drive = base.vehicle.service_drive.clone();
    assert_eq!(changes(&base, &back), Vec::new());

    let day = cycle::load("industry_partner").unwrap();
    let reefer = ServiceLoad::default_reefer();
    let case = |p: &Params, s: &ServiceLoad| Case::new(p.clone(), day.clone(), s.clone()).unwrap();
    let thesis = case(&base, &reefer);
    let by_alt = case(&alt, &reefer);
    let by_unit = case(&unit, &reefer);
    let no_reefer = case(&base, &ServiceLoad::load("none").unwrap());
    // The thesis' van is as it was (docs/model.md §13, the case study's reproduction).
    assert_eq!(thesis.conventional.fuel_l, 14.783281087499759);
    // The alternator takes P_aux/0.539 of shaft work where the thesis' belt takes P_aux.
    assert!(by_alt.conventional.fuel_l > thesis.conventional.fuel_l);
    let ratio =
        by_alt.conventional.ledger.service_drive_j / thesis.conventional.ledger.service_drive_j;
    assert!((ratio * 0.55 * 0.98 - 1.0).abs() < 1e-12, "{ratio}");
    // A separate unit: the van's engine burns what it burns with no reefer, the unit adds
    // its map's litres, 0.60 + 0.325 × 1.1 = 0.9575 L/h over the reefer's 600 s of every 900 s.
    assert_eq!(
        by_unit.conventional.fuel_l,
        no_reefer.conventional.fuel_l + by_unit.conventional.unit_fuel_l
    );
    let on_s = (0..by_unit.steps.len())
        .filter(|k| (*k as f64 * by_unit.dt_s) % 900.0 < 600.0)
        .count() as f64
        * by_unit.dt_s;
    let want = 0.9575 * on_s / 3600.0;
    assert!(
        (by_unit.conventional.unit_fuel_l / want - 1.0).abs() < 1e-12,
        "unit fuel {} L against {want} L",
        by_unit.conventional.unit_fuel_l
    );
    // The RAPS van powers the reefer from its pack whatever the baseline: its day is the same.
    let d = raps::design::Design::parse("EV12_8DA_A:2:0.70:0.76", &base.banks).unwrap();
    let e0 = raps::sim::evaluate(&thesis, &d);
    for c in [&by_alt, &by_unit] {
        let e = raps::sim::evaluate(c, &d);
        assert_eq!(e.fuel_l_per_day, e0.fuel_l_per_day);
        assert!(e.costs.fuel_saving > e0.costs.fuel_saving);
    }
}
