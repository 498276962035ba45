//! How the report writes numbers: table cells ([`money`], [`years`], [`delta`]) and prose
//! ([`amount`], [`amount_signed`], [`per_l`], [`per_kwh`]: every amount with its currency's
//! symbol, through [`amount`]), plus the day names.
//!
//! One number format everywhere, figures included ([`number`], [`signed`], [`grouped`]):
//! the real minus sign U+2212 (never "−0"), thousands separators, Rust's `{:.N}` rounding at
//! the decimals asked for (to nearest, ties to even on the binary value), and no zero-width
//! or other invisible characters. Figure ticks and
//! value labels call these functions, so an axis reads like its bars.

pub use crate::econ::Money;
use crate::sim::Evaluation;

/// A table cell in dollars with one decimal, thousands separators and the minus sign
/// (`−1,234.5`), "—" when not finite.
pub fn money(x: f64) -> String {
    number(x, 1)
}

/// J of an evaluation, or "infeasible" (by its flag).
pub fn objective(e: &Evaluation) -> String {
    if e.feasible {
        money(e.costs.objective)
    } else {
        "infeasible".into()
    }
}

/// Years with two decimals, "never" when not finite or negative.
pub fn years(x: f64) -> String {
    if x.is_finite() && x >= 0.0 {
        format!("{x:.2}")
    } else {
        "never".into()
    }
}

/// The relative difference of `ours` to `theirs`, "+4.1 %".
pub fn delta(ours: f64, theirs: f64) -> String {
    if theirs == 0.0 || !ours.is_finite() {
        return "—".into();
    }
    format!("{} %", signed(100.0 * (ours - theirs) / theirs.abs(), 1))
}

/// `x` with `decimals` decimals, thousands separators and the minus sign U+2212 (no sign on
/// a value that rounds to zero): `−1,234.5`; "—" when not finite.
pub fn number(x: f64, decimals: usize) -> String {
    signed_with(x, decimals, "", "")
}

/// A large count in words, three significant figures: `3.71 billion`, `812 million`; below a
/// million, grouped in full (`45,000`). For prose, where `3.706e9` would not read.
pub fn count(x: f64) -> String {
    if !x.is_finite() {
        return "—".into();
    }
    let a = x.abs();
    let (scale, word) = if a >= 1e12 {
        (1e12, "trillion")
    } else if a >= 1e9 {
        (1e9, "billion")
    } else if a >= 1e6 {
        (1e6, "million")
    } else {
        return number(x, 0);
    };
    let v = x / scale;
    let decimals = if v.abs() >= 100.0 {
        0
    } else if v.abs() >= 10.0 {
        1
    } else {
        2
    };
    format!("{} {word}", number(v, decimals))
}

/// [`number`] with a sign on positive values too: `+1,234`, `−5.0`, `0`.
pub fn signed(x: f64, decimals: usize) -> String {
    signed_with(x, decimals, "+", "")
}

/// The digits of `|x|` at `decimals`, grouped in thousands: `1,234,567.89`.
pub fn grouped(x: f64, decimals: usize) -> String {
    let digits = format!("{:.*}", decimals, x.abs());
    let (int, frac) = match digits.split_once('.') {
        Some((i, f)) => (i, Some(f)),
        None => (digits.as_str(), None),
    };
    let mut out = String::new();
    for (i, c) in int.chars().enumerate() {
        if i > 0 && (int.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    if let Some(f) = frac {
        out.push('.');
        out.push_str(f);
    }
    out
}

/// `prefix` (e.g. a currency symbol) after the sign: `−$1,499`, `+$2,306`; `plus` is the
/// sign written on positive values ("" or "+").
fn signed_with(x: f64, decimals: usize, plus: &str, prefix: &str) -> String {
    if !x.is_finite() {
        return "—".into();
    }
    let body = grouped(x, decimals);
    let zero = !body.bytes().any(|b| (b'1'..=b'9').contains(&b));
    let sign = if zero {
        ""
    } else if x < 0.0 {
        "−"
    } else {
        plus
    };
    format!("{sign}{prefix}{body}")
}

/// Whole units of `m` with thousands separators and its symbol: `C$3,472`, `−US$1,499`
/// (the one rounding rule of amounts in prose: to the whole unit).
pub fn amount(x: f64, m: Money) -> String {
    if !x.is_finite() {
        return "—".into();
    }
    let digits = format!("{:.0}", x.abs());
    let mut grouped = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            grouped.push(',');
        }
        grouped.push(c);
    }
    let sym = m.symbol();
    if x.round() < 0.0 {
        format!("−{sym}{grouped}")
    } else {
        format!("{sym}{grouped}")
    }
}

/// [`amount`] with a sign on gains too: `+C$2,306`, `−C$1,499`.
/// The capital lines beyond the hardware in words, for a report's cost note: ` Capex
/// includes, per vehicle: installation (8 h × 35/h) US$280, charger US$600.`; empty without
/// any.
pub fn capital_lines(lines: &[(String, f64)], m: Money) -> String {
    if lines.is_empty() {
        return String::new();
    }
    let parts: Vec<String> = lines
        .iter()
        .map(|(name, x)| format!("{name} {}", amount(*x, m)))
        .collect();
    format!(" It includes, per vehicle: {}.", parts.join(", "))
}

pub fn amount_signed(x: f64, m: Money) -> String {
    if x.is_finite() && x.round() > 0.0 {
        format!("+{}", amount(x, m))
    } else {
        amount(x, m)
    }
}

/// A fuel price to the cent: `C$1.94/L`.
pub fn per_l(x: f64, m: Money) -> String {
    format!("{}{x:.2}/L", m.symbol())
}

/// An electricity price to the cent: `C$0.14/kWh`.
pub fn per_kwh(x: f64, m: Money) -> String {
    format!("{}{x:.2}/kWh", m.symbol())
}

/// A header or label written with a bare `$` in the currency's symbol: `capex $` →
/// `capex C$`, `$/L` → `C$/L`.
pub fn in_currency(text: &str, m: Money) -> String {
    text.replace('$', m.symbol())
}

/// The report's name for a shipped day, or the cycle's own name.
pub fn pretty_cycle(name: &str) -> &str {
    match name {
        "industry_partner" => "Industry-partner day",
        "general" => "General day",
        other => other,
    }
}

/// A day in running text: `industry-partner day`, `general day`, `nycc cycle`.
pub fn day_phrase(name: &str) -> String {
    match name {
        "industry_partner" | "general" => pretty_cycle(name).to_lowercase(),
        other => format!("{other} cycle"),
    }
}

/// A design in words: `2 × EV12_8DA_A (SOC 0.70–0.76)`.
pub fn design_words(e: &Evaluation, bank: &str) -> String {
    format!(
        "{} × {bank} (SOC {:.2}–{:.2})",
        e.design.banks, e.design.soc_low, e.design.soc_high
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn large_counts_read_in_words() {
        assert_eq!(count(3.706e9), "3.71 billion");
        assert_eq!(count(812_345_678.0), "812 million");
        assert_eq!(count(12_345_678.0), "12.3 million");
        assert_eq!(count(45_000.0), "45,000");
        assert_eq!(count(f64::NAN), "—");
    }

    #[test]
    fn amounts_carry_their_currency() {
        let cad = Money::THESIS;
        let usd: Money = "USD-2025".parse().unwrap();
        assert_eq!(amount(3472.4, cad), "C$3,472");
        assert_eq!(amount(-1498.7, usd), "−US$1,499");
        assert_eq!(amount(999.4, cad), "C$999");
        assert_eq!(amount(1_234_567.0, cad), "C$1,234,567");
        assert_eq!(amount(-0.2, cad), "C$0");
        assert_eq!(amount(f64::INFINITY, cad), "—");
        assert_eq!(amount_signed(2305.6, cad), "+C$2,306");
        assert_eq!(amount_signed(-2305.6, usd), "−US$2,306");
        assert_eq!(per_l(1.9449, cad), "C$1.94/L");
        assert_eq!(per_kwh(0.131, usd), "US$0.13/kWh");
    }

    #[test]
    fn numbers_read_alike_everywhere() {
        assert_eq!(number(-1234.56, 1), "−1,234.6");
        assert_eq!(number(-0.04, 1), "0.0");
        assert_eq!(number(-0.0, 0), "0");
        assert_eq!(number(12_345_678.0, 0), "12,345,678");
        assert_eq!(number(0.755, 3), "0.755");
        assert_eq!(signed(5.0, 0), "+5");
        assert_eq!(signed(-5.0, 0), "−5");
        assert_eq!(signed(0.2, 0), "0");
        assert_eq!(grouped(-1000.0, 0), "1,000");
        for s in [
            number(-5000.0, 0),
            amount(-953.0, Money::THESIS),
            amount_signed(-953.0, Money::THESIS),
        ] {
            assert!(
                s.chars().all(|c| !c.is_whitespace()
                    && !matches!(c, '\u{200b}'..='\u{200f}' | '\u{2060}' | '\u{feff}' | '-')),
                "{s:?}"
            );
        }
    }
}
