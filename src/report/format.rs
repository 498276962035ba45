//! How the report writes numbers: table cells ([`money`], [`years`], [`delta`]) and prose
//! ([`amount`], [`amount_signed`], [`per_l`], [`per_kwh`]: every amount with its currency's
//! symbol, through [`amount`]), plus the day names.

pub use crate::econ::Money;
use crate::sim::Evaluation;

/// A table cell in dollars with one decimal, "—" when not finite.
pub fn money(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.1}")
    } else {
        "—".into()
    }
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
    format!("{:+.1} %", 100.0 * (ours - theirs) / theirs.abs())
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
}
