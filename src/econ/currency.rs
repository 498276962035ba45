//! The currency and price year every amount of a run is in (docs/model.md §11 (money)). Money
//! fields of the machine-readable outputs are named `…_money`; the document or record
//! carries the [`Money`] label beside them (`"currency": "CAD-2016"`).

use serde::{Deserialize, Serialize};
use std::fmt;

/// A currency raps prices in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Currency {
    /// Canadian dollars (the thesis' prices).
    #[serde(rename = "CAD")]
    Cad,
    /// United States dollars.
    #[serde(rename = "USD")]
    Usd,
}

impl Currency {
    /// The ISO 4217 code: `CAD`, `USD`.
    pub fn code(self) -> &'static str {
        match self {
            Currency::Cad => "CAD",
            Currency::Usd => "USD",
        }
    }

    /// The symbol reports print before an amount: `C$`, `US$`.
    pub fn symbol(self) -> &'static str {
        match self {
            Currency::Cad => "C$",
            Currency::Usd => "US$",
        }
    }
}

/// A currency at a price year: what every money amount of a run is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Money {
    pub currency: Currency,
    pub price_year: u32,
}

impl Money {
    /// The thesis' prices: Canadian dollars of 2016.
    pub const THESIS: Money = Money {
        currency: Currency::Cad,
        price_year: 2016,
    };

    /// The symbol, `C$` or `US$`.
    pub fn symbol(self) -> &'static str {
        self.currency.symbol()
    }
}

impl fmt::Display for Money {
    /// The label of the outputs' `currency` field: `CAD-2016`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}-{}", self.currency.code(), self.price_year)
    }
}

impl Serialize for Money {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Money {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

impl std::str::FromStr for Money {
    type Err = String;

    /// `CAD-2016`, `USD-2025`.
    fn from_str(s: &str) -> Result<Money, String> {
        let bad = || format!("expected a currency label such as CAD-2016 or USD-2025, found `{s}`");
        let (code, year) = s.split_once('-').ok_or_else(bad)?;
        let currency = match code {
            "CAD" => Currency::Cad,
            "USD" => Currency::Usd,
            _ => return Err(bad()),
        };
        let price_year: u32 = year.parse().map_err(|_| bad())?;
        if !(1990..=2100).contains(&price_year) {
            return Err(bad());
        }
        Ok(Money {
            currency,
            price_year,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_read_back() {
        assert_eq!(Money::THESIS.to_string(), "CAD-2016");
        let m: Money = "USD-2025".parse().unwrap();
        assert_eq!(m.currency, Currency::Usd);
        assert_eq!(m.price_year, 2025);
        assert_eq!(m.symbol(), "US$");
        for bad in ["usd-2025", "EUR-2020", "CAD", "CAD-20x6", "CAD-1850"] {
            assert!(bad.parse::<Money>().is_err(), "{bad}");
        }
        let json = serde_json::to_string(&Money::THESIS).unwrap();
        assert_eq!(json, "\"CAD-2016\"");
        assert_eq!(serde_json::from_str::<Money>(&json).unwrap(), Money::THESIS);
    }
}
