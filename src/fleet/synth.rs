//! Synthetic delivery days built from the shipped EPA cycles, with stop counts and durations
//! drawn from stated distributions, and a GPS track (positions integrated along a path with
//! elevation) so that logs written from them exercise the whole ingestion pipeline.
//! [`day`] makes one day; [`super::synth_write`] writes a fleet of them.
//!
//! # A day
//! 1. Leaving the depot: standing U(60, 300) s.
//! 2. Outbound highway: `highway_legs` HWFET runs (regional 2; suburban 1 with probability ½;
//!    urban none).
//! 3. Deliveries: N ~ Poisson(λ) clamped to [3, 120]. Before each delivery the van drives
//!    1 + Poisson(μ) *micro-trips* (standstill to standstill pieces of the shipped UDDS and NYCC
//!    cycles, drawn uniformly from the class's pool), with traffic stops between them of
//!    LogNormal(median 12 s, σ 0.7) clamped to [2, 120] s; regional days drive a HWFET instead
//!    with probability 0.3. Each delivery stop lasts LogNormal(median m, σ) clamped to
//!    [30, 3600] s. Halfway, a lunch stop U(1200, 2700) s with probability 0.6. No delivery
//!    starts after 10 h on the road.
//! 4. Back: the same highway legs, then standing U(30, 120) s.
//!
//! | class | λ deliveries | μ micro-trips | stop median m, σ | pool | highway legs |
//! |---|---|---|---|---|---|
//! | urban | 45 | 1.5 | 150 s, 0.9 | NYCC + UDDS | 0 |
//! | suburban | 25 | 1.0 | 180 s, 0.8 | UDDS | 1 w.p. ½ |
//! | regional | 12 | 1.0 | 300 s, 0.8 | UDDS | 2 |
//!
//! These are chosen in the spirit of the published summaries of delivery-vehicle duty cycles
//! in NREL's Fleet DNA project (Walkowicz, Kelly, Duran, Burton: "Fleet DNA Project Data",
//! NREL 2014; per-day metrics as defined in NREL/TP-5400-62572): urban parcel vans make tens of
//! stops a day, most stops last one to a few minutes with a long right tail (hence the
//! log-normal), daily distances of tens to ~150 km and an idle/stopped share of roughly 30-60 %.
//! They are not fitted to that data set; the shape (Poisson counts, log-normal dwell) is the
//! usual choice for such statistics.
//!
//! # The track
//! From a depot near 43.45° N 80.49° W (jittered per vehicle), the heading wanders by
//! N(0, 0.02 rad) per moving second and turns by −90°, 0 or +90° at each stop; each second
//! moves the trapezoid distance `(v_{k−1} + v_k)/2` along a great circle, so the haversine
//! distance of the track equals the trace's distance. Elevation is
//! `h(s) = h₀ + 12 sin(2πs/2500 + φ₁) + 4 sin(2πs/700 + φ₂)` m over driven distance s (grades up
//! to 6.6 %), and the cycle's grade is its exact slope dh/ds.

use crate::cycle::log::destination;
use crate::cycle::{self, DriveCycle, STOP_SPEED_MPS};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::sync::OnceLock;

/// A class of synthetic delivery day.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SynthClass {
    Urban,
    Suburban,
    Regional,
}

impl SynthClass {
    pub const ALL: [SynthClass; 3] = [
        SynthClass::Urban,
        SynthClass::Suburban,
        SynthClass::Regional,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            SynthClass::Urban => "urban",
            SynthClass::Suburban => "suburban",
            SynthClass::Regional => "regional",
        }
    }

    fn params(self) -> ClassParams {
        match self {
            SynthClass::Urban => ClassParams {
                deliveries: 45.0,
                micro: 1.5,
                stop_median_s: 150.0,
                stop_sigma: 0.9,
                nycc: true,
                highway: 0.0,
            },
            SynthClass::Suburban => ClassParams {
                deliveries: 25.0,
                micro: 1.0,
                stop_median_s: 180.0,
                stop_sigma: 0.8,
                nycc: false,
                highway: 0.5,
            },
            SynthClass::Regional => ClassParams {
                deliveries: 12.0,
                micro: 1.0,
                stop_median_s: 300.0,
                stop_sigma: 0.8,
                nycc: false,
                highway: 2.0,
            },
        }
    }
}

struct ClassParams {
    deliveries: f64,
    micro: f64,
    stop_median_s: f64,
    stop_sigma: f64,
    nycc: bool,
    /// Highway legs each way; a fraction is a probability of one leg.
    highway: f64,
}

/// Stops longer than this have the logger off (ignition off), s.
pub const LOGGER_OFF_STOP_S: usize = 300;
/// Latest start of a delivery, s after leaving.
const MAX_ROAD_S: usize = 36_000;
/// Depot of vehicle 0 (Waterloo, Ontario), degrees.
pub const DEPOT: (f64, f64) = (43.45, -80.49);

/// One synthetic day with its track.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthDay {
    /// Speed (m/s) and exact grade of the track's elevation, 1 s.
    pub cycle: DriveCycle,
    /// Per sample: latitude and longitude (degrees) and elevation (m).
    pub lat_deg: Vec<f64>,
    pub lon_deg: Vec<f64>,
    pub elevation_m: Vec<f64>,
    /// Local start time, s after midnight.
    pub start_s: f64,
    /// Deliveries made.
    pub deliveries: usize,
    /// Sample ranges `[a, b)` inside long stops where the logger is off.
    pub logger_off: Vec<(usize, usize)>,
    /// Cargo at departure, kg (U(150, 600), rounded to 10 kg).
    pub cargo_mass_kg: f64,
}

/// SplitMix64: one well-mixed 64-bit value from seed parts.
pub fn mix(parts: &[u64]) -> u64 {
    let mut z: u64 = 0x9E37_79B9_7F4A_7C15;
    for p in parts {
        z ^= p
            .wrapping_add(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(z << 6)
            .wrapping_add(z >> 2);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
    }
    z
}

/// Standstill-to-standstill pieces of a shipped cycle (each starts and ends at 0).
fn micro_trips(name: &str) -> Vec<Vec<f64>> {
    let c = cycle::load(name).expect("shipped cycle");
    let v = c.speed_mps;
    let mut out = Vec::new();
    let mut start: Option<usize> = None;
    for k in 1..v.len() {
        let moving = v[k] >= STOP_SPEED_MPS;
        if moving && start.is_none() {
            start = Some(k - 1);
        }
        if !moving && let Some(a) = start.take() {
            let mut piece: Vec<f64> = v[a..=k].to_vec();
            piece[0] = 0.0;
            *piece.last_mut().unwrap_or(&mut 0.0) = 0.0;
            if piece.len() > 5 {
                out.push(piece);
            }
        }
    }
    out
}

/// Micro-trips of UDDS, of NYCC, and one HWFET run.
type Pools = (Vec<Vec<f64>>, Vec<Vec<f64>>, Vec<f64>);

fn pools() -> &'static Pools {
    static POOLS: OnceLock<Pools> = OnceLock::new();
    POOLS.get_or_init(|| {
        let mut hw = cycle::load("hwfet").expect("shipped cycle").speed_mps;
        hw[0] = 0.0;
        if let Some(l) = hw.last_mut() {
            *l = 0.0;
        }
        (micro_trips("udds"), micro_trips("nycc"), hw)
    })
}

fn normal(rng: &mut StdRng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
}

fn lognormal(rng: &mut StdRng, median: f64, sigma: f64, lo: f64, hi: f64) -> f64 {
    (median * (sigma * normal(rng)).exp()).clamp(lo, hi).round()
}

/// Poisson(λ) by Knuth's product method (λ ≤ 100 here).
fn poisson(rng: &mut StdRng, lambda: f64) -> usize {
    let limit = (-lambda).exp();
    let mut p = 1.0;
    let mut k = 0;
    loop {
        p *= rng.random::<f64>();
        if p <= limit || k > 1000 {
            return k;
        }
        k += 1;
    }
}

fn uniform(rng: &mut StdRng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

struct Builder {
    v: Vec<f64>,
    /// Indices where a stop (of any kind) starts, with its length.
    stops: Vec<(usize, usize)>,
}

impl Builder {
    fn drive(&mut self, piece: &[f64]) {
        self.v.extend_from_slice(&piece[1..]);
    }
    fn stand(&mut self, s: usize) {
        self.stops.push((self.v.len() - 1, s));
        self.v.extend(std::iter::repeat_n(0.0, s));
    }
}

/// Local date of day `index` of a synthetic fleet: weekdays from Monday 2024-03-04.
pub fn date_of(index: usize) -> String {
    let d = jiff::civil::date(2024, 3, 4);
    let offset = (index / 5) * 7 + index % 5;
    d.checked_add(jiff::Span::new().days(offset as i64))
        .map(|d| d.to_string())
        .unwrap_or_else(|_| format!("day{index}"))
}

/// One synthetic day of `class` for (seed, vehicle, day index): deterministic.
// long: the synthetic day over one random stream; splitting would have to thread the stream and
// keep its draw order.
pub fn day(class: SynthClass, seed: u64, vehicle: u64, index: u64) -> SynthDay {
    let mut rng = StdRng::seed_from_u64(mix(&[seed, vehicle, index, class as u64]));
    let p = class.params();
    let (udds, nycc, hwfet) = pools();
    let mut b = Builder {
        v: vec![0.0],
        stops: Vec::new(),
    };
    let start_s = (6.5 * 3600.0 + uniform(&mut rng, 0.0, 5400.0)).round();
    let cargo_mass_kg = (uniform(&mut rng, 150.0, 600.0) / 10.0).round() * 10.0;
    b.stand(uniform(&mut rng, 60.0, 300.0).round() as usize);
    let legs = if p.highway >= 1.0 {
        p.highway as usize
    } else {
        (rng.random::<f64>() < p.highway) as usize
    };
    for _ in 0..legs {
        b.drive(hwfet);
    }
    let n = poisson(&mut rng, p.deliveries).clamp(3, 120);
    let lunch_at = if rng.random::<f64>() < 0.6 {
        Some(n / 2)
    } else {
        None
    };
    let mut made = 0;
    for i in 0..n {
        if b.v.len() > MAX_ROAD_S {
            break;
        }
        if class == SynthClass::Regional && rng.random::<f64>() < 0.3 {
            b.drive(hwfet);
        } else {
            let trips = 1 + poisson(&mut rng, p.micro);
            for t in 0..trips {
                if t > 0 {
                    b.stand(lognormal(&mut rng, 12.0, 0.7, 2.0, 120.0) as usize);
                }
                let use_nycc = p.nycc && rng.random::<f64>() < 0.5;
                let pool = if use_nycc { nycc } else { udds };
                let k = rng.random_range(0..pool.len());
                b.drive(&pool[k]);
            }
        }
        b.stand(lognormal(&mut rng, p.stop_median_s, p.stop_sigma, 30.0, 3600.0) as usize);
        made += 1;
        if lunch_at == Some(i) {
            b.stand(uniform(&mut rng, 1200.0, 2700.0).round() as usize);
        }
    }
    for _ in 0..legs {
        b.drive(hwfet);
    }
    b.stand(uniform(&mut rng, 30.0, 120.0).round() as usize);

    // Track: heading random walk, turns at stops, great-circle steps.
    let jitter = |r: &mut StdRng| uniform(r, -0.05, 0.05);
    let mut vr = StdRng::seed_from_u64(mix(&[seed, vehicle, u64::MAX]));
    let depot = (DEPOT.0 + jitter(&mut vr), DEPOT.1 + jitter(&mut vr));
    let phase = (
        uniform(&mut rng, 0.0, 2.0 * PI),
        uniform(&mut rng, 0.0, 2.0 * PI),
    );
    let h0 = 330.0 + uniform(&mut rng, -20.0, 20.0);
    let elevation = |s: f64| {
        h0 + 12.0 * (2.0 * PI * s / 2500.0 + phase.0).sin()
            + 4.0 * (2.0 * PI * s / 700.0 + phase.1).sin()
    };
    let slope = |s: f64| {
        12.0 * 2.0 * PI / 2500.0 * (2.0 * PI * s / 2500.0 + phase.0).cos()
            + 4.0 * 2.0 * PI / 700.0 * (2.0 * PI * s / 700.0 + phase.1).cos()
    };
    let n = b.v.len();
    let mut lat = Vec::with_capacity(n);
    let mut lon = Vec::with_capacity(n);
    let mut ele = Vec::with_capacity(n);
    let mut grade = Vec::with_capacity(n);
    let mut heading = uniform(&mut rng, 0.0, 2.0 * PI);
    let (mut la, mut lo) = depot;
    let mut s = 0.0;
    let mut stop_iter = b.stops.iter().peekable();
    for k in 0..n {
        if k > 0 {
            let d = 0.5 * (b.v[k - 1] + b.v[k]);
            if d > 0.0 {
                heading += 0.02 * normal(&mut rng);
                (la, lo) = destination(la, lo, heading, d);
                s += d;
            }
        }
        while stop_iter.peek().is_some_and(|st| st.0 == k) {
            heading += [-PI / 2.0, 0.0, PI / 2.0][rng.random_range(0..3)];
            stop_iter.next();
        }
        lat.push(la);
        lon.push(lo);
        ele.push(elevation(s));
        grade.push(slope(s));
    }
    let logger_off = b
        .stops
        .iter()
        .filter(|(_, len)| *len > LOGGER_OFF_STOP_S)
        .map(|(a, len)| (a + 1, a + len))
        .collect();
    SynthDay {
        cycle: DriveCycle {
            name: format!("synth_{}_{vehicle}_{index}", class.as_str()),
            source: format!("synth:{}", class.as_str()),
            dt_s: 1.0,
            speed_mps: b.v,
            grade,
            notices: Vec::new(),
        },
        lat_deg: lat,
        lon_deg: lon,
        elevation_m: ele,
        start_s,
        deliveries: made,
        logger_off,
        cargo_mass_kg,
    }
}
