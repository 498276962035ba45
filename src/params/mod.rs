//! Run parameters: vehicle, battery catalogue and economics, from the embedded presets or
//! user files, with `path=value` overrides, every number checked against its range.
//!
//! Presets live in `src/presets/` and are embedded in the binary ([`export_presets`] writes
//! them out as editable templates). A user file replaces a whole preset (`--vehicle FILE`,
//! `--banks FILE`, `--economics FILE`): TOML in the preset's shape, or JSON — `raps params`
//! output (its `vehicle`, `banks` or `economics` member) or the part alone. `--set` changes
//! single values, e.g. `vehicle.body.cargo_mass_kg=500`, `economics.fuel_price_per_l=1.8` or
//! `banks.bank.EV12_8DA_A.price_money=700` (array entries are picked by `name`).
//!
//! - [`validate`]: every parameter's physical range, in one table;
//! - [`source`]: reading the parts, applying overrides, and naming the source of a bad
//!   value (`--set path`, `--fuel-price`, or `file:line: field`).

pub mod paths;
pub mod source;
pub mod validate;

use crate::econ::Economics;
use crate::error::InputError;
use crate::fsio::{FsError, FsResult};
use crate::vehicle::{Bank, Chemistry, Vehicle};
use serde::{Deserialize, Serialize};
use source::Source;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Embedded vehicle presets.
pub const VEHICLES: &[(&str, &str)] = &[
    (
        "gmc_savana_2500",
        include_str!("../presets/gmc_savana_2500.toml"),
    ),
    (
        "ford_transit_connect",
        include_str!("../presets/ford_transit_connect.toml"),
    ),
    (
        "ford_transit_250",
        include_str!("../presets/ford_transit_250.toml"),
    ),
    (
        "chevrolet_express_1500",
        include_str!("../presets/chevrolet_express_1500.toml"),
    ),
    (
        "isuzu_npr_hd_diesel",
        include_str!("../presets/isuzu_npr_hd_diesel.toml"),
    ),
    ("thesis_like", include_str!("../presets/thesis_like.toml")),
];
/// Embedded generator catalogue (belt alternators and PTO generators, `fleet::generators`).
pub const GENERATORS: &str = include_str!("../presets/generators.toml");
/// Embedded battery catalogue.
pub const BANKS: &str = include_str!("../presets/banks.toml");
/// Embedded economics presets (docs/model.md §11 (money)); the first is the default.
pub const ECONOMICS_PRESETS: &[(&str, &str)] = &[
    (
        "thesis_ontario_2016",
        include_str!("../presets/thesis_ontario_2016.toml"),
    ),
    ("us_2025", include_str!("../presets/us_2025.toml")),
    ("canada_2025", include_str!("../presets/canada_2025.toml")),
];
/// The default economics: the thesis' own (`thesis_ontario_2016`, CAD-2016).
pub const ECONOMICS: &str = ECONOMICS_PRESETS[0].1;

/// The battery catalogue: chemistries and banks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Catalogue {
    pub chemistry: BTreeMap<String, Chemistry>,
    pub bank: Vec<Bank>,
}

impl Catalogue {
    /// Index of the bank called `name`.
    pub fn index_of(&self, name: &str) -> Result<usize, InputError> {
        self.bank
            .iter()
            .position(|b| b.name == name)
            .ok_or_else(|| InputError::UnknownName {
                what: "battery bank",
                name: name.into(),
                known: self
                    .bank
                    .iter()
                    .map(|b| b.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// The chemistry of bank `i`.
    pub fn chemistry_of(&self, i: usize) -> &Chemistry {
        &self.chemistry[&self.bank[i].chemistry]
    }

    /// Checks every chemistry and bank ([`validate::catalogue`]).
    pub fn validate(&self) -> Result<(), validate::Violation> {
        validate::catalogue(self)
    }
}

/// Everything the model needs apart from the cycles and the design.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Params {
    pub vehicle: Vehicle,
    pub banks: Catalogue,
    pub economics: Economics,
}

/// A flag that sets one parameter (e.g. `--fuel-price` sets `economics.fuel_price_per_l`).
#[derive(Debug, Clone, PartialEq)]
pub struct FlagValue {
    /// The flag, as errors name it (`--fuel-price`).
    pub flag: String,
    /// The parameter it sets (`economics.fuel_price_per_l`).
    pub path: String,
    pub value: f64,
}

/// Where each part of [`Params`] comes from, and overrides to apply.
#[derive(Debug, Clone, Default)]
pub struct ParamSources {
    /// Preset name or file (TOML, or JSON such as `raps params` output); default
    /// `gmc_savana_2500`.
    pub vehicle: Option<String>,
    /// File of a battery catalogue; default the embedded one.
    pub banks: Option<String>,
    /// Economics preset name (`thesis_ontario_2016`, `us_2025`, `canada_2025`) or file;
    /// default `thesis_ontario_2016`.
    pub economics: Option<String>,
    /// `path=value` overrides, applied in order.
    pub set: Vec<String>,
    /// Flags that set single parameters, applied after `set`.
    pub flags: Vec<FlagValue>,
}

/// The three parts, their sources, and the overrides that changed them.
struct Loading {
    root: toml::Value,
    sources: [Source; 3],
    /// `(path, label)` of every override, in order.
    origins: Vec<(String, String)>,
}

const PARTS: [&str; 3] = ["vehicle", "banks", "economics"];

impl Loading {
    fn part<T: serde::de::DeserializeOwned>(&self, name: &str) -> Result<T, toml::de::Error> {
        self.root
            .get(name)
            .cloned()
            .unwrap_or(toml::Value::Table(Default::default()))
            .try_into()
    }

    /// The part `path` lies in converts to its type (an override of the wrong kind, e.g. an
    /// unknown variant, is blamed on the override).
    fn check_types(&self, path: &str, label: &str) -> Result<(), InputError> {
        let bad = |e: toml::de::Error| InputError::value(label, e.message().to_string());
        match path.split('.').next() {
            Some("vehicle") => self.part::<Vehicle>("vehicle").map(drop).map_err(bad),
            Some("banks") => self.part::<Catalogue>("banks").map(drop).map_err(bad),
            Some("economics") => self.part::<Economics>("economics").map(drop).map_err(bad),
            _ => Ok(()),
        }
    }

    fn blame(&self, part: usize, v: &validate::Violation) -> InputError {
        source::blame(PARTS[part], &self.sources[part], v, &self.origins)
    }
}

impl Params {
    /// The defaults: GMC Savana 2500, the six banks, the thesis' economics (CAD-2016).
    pub fn defaults() -> Params {
        Params::load(&ParamSources::default()).expect("embedded presets are valid")
    }

    /// Loads, overrides and validates. An error names where the bad value came from: the
    /// `--set` path or flag that set it, or the file, line and field.
    pub fn load(src: &ParamSources) -> Result<Params, InputError> {
        let sources = [
            source::open(src.vehicle.as_deref(), VEHICLES, "vehicle")?,
            source::open(
                src.banks.as_deref(),
                &[("banks", BANKS)],
                "battery catalogue",
            )?,
            source::open(src.economics.as_deref(), ECONOMICS_PRESETS, "economics")?,
        ];
        let mut root = toml::Table::new();
        root.insert(
            "vehicle".into(),
            source::read::<Vehicle>(&sources[0], "vehicle")?,
        );
        root.insert(
            "banks".into(),
            source::read::<Catalogue>(&sources[1], "banks")?,
        );
        root.insert(
            "economics".into(),
            source::read::<Economics>(&sources[2], "economics")?,
        );
        Loading {
            root: toml::Value::Table(root),
            sources,
            origins: Vec::new(),
        }
        .finish(&src.set, &src.flags, true)
    }

    /// These parameters with `set` overrides and `flags` applied and validated, as
    /// [`Params::load`] applies them to files (`label` names these parameters in an error
    /// that is not blamed on an override, e.g. `fleet vehicle van_03`).
    pub fn overridden(
        &self,
        label: &str,
        set: &[String],
        flags: &[FlagValue],
    ) -> Result<Params, InputError> {
        let bad = |e: String| InputError::file(label, e);
        let mut root = toml::Table::new();
        let mut sources = Vec::new();
        for (name, value) in [
            ("vehicle", toml::Value::try_from(&self.vehicle)),
            ("banks", toml::Value::try_from(&self.banks)),
            ("economics", toml::Value::try_from(&self.economics)),
        ] {
            let value = value.map_err(|e| bad(e.to_string()))?;
            sources.push(source::Source {
                label: format!("{label} ({name})"),
                text: toml::to_string(&value).map_err(|e| bad(e.to_string()))?,
                json: false,
            });
            root.insert(name.into(), value);
        }
        Loading {
            root: toml::Value::Table(root),
            sources: sources.try_into().expect("three parts"),
            origins: Vec::new(),
        }
        .finish(set, flags, false)
    }
}

impl Loading {
    /// Applies the overrides, then converts and validates the three parts. With `by_fuel`
    /// (files loaded for one vehicle), a vehicle that burns diesel takes the economics' diesel
    /// price and CO₂ ([`Economics::for_diesel_vehicle`]) unless an override set its fuel price
    /// or CO₂ itself; parameters already resolved (a fleet's, [`Params::overridden`]) keep
    /// theirs.
    fn finish(
        mut self,
        set: &[String],
        flags: &[FlagValue],
        by_fuel: bool,
    ) -> Result<Params, InputError> {
        let l = &mut self;
        for s in set {
            let (path, indexed) = source::apply_set(&mut l.root, s)?;
            let label = format!("--set {path}");
            l.check_types(&path, &label)?;
            if indexed != path {
                l.origins.push((indexed, label.clone()));
            }
            l.origins.push((path, label));
        }
        for f in flags {
            source::set_number(&mut l.root, &f.path, f.value);
            l.origins.push((f.path.clone(), f.flag.clone()));
        }
        let file_error =
            |i: usize, e: toml::de::Error| InputError::file(&l.sources[i].label, e.message());
        let vehicle: Vehicle = l.part("vehicle").map_err(|e| file_error(0, e))?;
        let banks: Catalogue = l.part("banks").map_err(|e| file_error(1, e))?;
        let mut economics: Economics = l.part("economics").map_err(|e| file_error(2, e))?;
        if by_fuel && vehicle.engine.fuel_density_kgpl >= crate::econ::DIESEL_DENSITY_MIN_KG_PER_L {
            let set_by_user = |p: &str| l.origins.iter().any(|(o, _)| o == p);
            economics = economics.for_diesel_vehicle(
                set_by_user("economics.fuel_price_per_l"),
                set_by_user("economics.co2_kg_per_l"),
            );
        }
        validate::vehicle(&vehicle).map_err(|v| l.blame(0, &v))?;
        validate::catalogue(&banks).map_err(|v| l.blame(1, &v))?;
        validate::economics(&economics).map_err(|v| l.blame(2, &v))?;
        Ok(Params {
            vehicle,
            banks,
            economics,
        })
    }
}

/// Writes every preset as an editable TOML template into `dir`: each vehicle
/// (`NAME.toml`), `banks.toml`, each economics preset (`NAME.toml`) and the shipped service load
/// (`reefer_1100w.toml`). A file that is already there is never replaced (the whole export
/// is refused before anything is written). Returns the files written.
pub fn export_presets(dir: &Path) -> FsResult<Vec<PathBuf>> {
    let mut files: Vec<(String, String, String)> = Vec::new();
    for (name, text) in VEHICLES {
        files.push((format!("{name}.toml"), "--vehicle".into(), text.to_string()));
    }
    files.push(("banks.toml".into(), "--banks".into(), BANKS.into()));
    for (name, text) in ECONOMICS_PRESETS {
        files.push((
            format!("{name}.toml"),
            "--economics".into(),
            text.to_string(),
        ));
    }
    for (name, text) in crate::cycle::service::SHIPPED {
        files.push((format!("{name}.toml"), "--service".into(), text.to_string()));
    }
    if dir.exists() && !dir.is_dir() {
        return Err(FsError::refused(
            "refusing to export the presets to",
            dir,
            "it is a file, not a folder",
        ));
    }
    for (name, _, _) in &files {
        let p = dir.join(name);
        if p.exists() {
            return Err(FsError::refused(
                "refusing to export the presets over",
                &p,
                "it is already there; export to a new or empty folder",
            ));
        }
    }
    let mut written = Vec::new();
    for (name, flag, text) in files {
        let p = dir.join(&name);
        let head = format!(
            "# Preset exported by raps {}: edit it and pass it with `{flag} {}`.\n",
            env!("CARGO_PKG_VERSION"),
            p.display()
        );
        crate::fsio::write_atomic(&p, format!("{head}{text}").as_bytes())?;
        written.push(p);
    }
    Ok(written)
}
