//! Number formatting shared by the tables, the captions and the plot axes.
//!
//! One rule everywhere: a number is written with a fixed count of significant digits; between
//! 0.001 and 100 000 in plain decimals, outside in engineering notation (a mantissa from 1 to 999
//! times a power of ten that is a multiple of three: `13.3×10⁻⁶`, never `0.00001`). Minus signs
//! are the typographic `−`. [`parse`] reads every form [`number`] writes, so tests can check
//! the labels of a figure.
//!
//! ```
//! use servolab_report::format::{number, parse};
//! assert_eq!(number(1.3312e-5, 3), "13.3×10⁻⁶");
//! assert_eq!(number(-0.258974, 3), "−0.259");
//! assert_eq!(number(614.452, 4), "614.5");
//! assert_eq!(parse("13.3×10⁻⁶"), Some(13.3e-6));
//! ```

const SUPERSCRIPTS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];

/// `v` with `significant` digits (at least 1), plain or in engineering notation (module doc).
/// Not-a-number and infinities are written "—" (a table cell without a value).
pub fn number(v: f64, significant: usize) -> String {
    if !v.is_finite() {
        return "—".into();
    }
    let significant = significant.max(1);
    if v == 0.0 {
        return "0".into();
    }
    let magnitude = v.abs();
    if (1e-3..1e5).contains(&magnitude) {
        return with_minus(&plain(v, significant));
    }
    let mut exponent = 3 * (magnitude.log10().floor() as i32).div_euclid(3);
    let mut mantissa = v / 10f64.powi(exponent);
    // Rounding can carry the mantissa to 1000 (999.96 → 1000): move to the next power.
    if plain(mantissa.abs(), significant).trim_start_matches('-') == "1000" {
        exponent += 3;
        mantissa = v / 10f64.powi(exponent);
    }
    format!(
        "{}×10{}",
        with_minus(&plain(mantissa, significant)),
        superscript(exponent)
    )
}

/// `v` rounded to `decimals` places with trailing zeros removed (`2.50` → `2.5`, `3.00` → `3`).
pub fn decimals(v: f64, decimals: usize) -> String {
    if !v.is_finite() {
        return "—".into();
    }
    let text = trim_zeros(format!("{v:.decimals$}"));
    with_minus(if text == "-0" { "0" } else { &text })
}

/// An optional value: [`number`] or "—".
pub fn optional(v: Option<f64>, significant: usize) -> String {
    v.map_or("—".into(), |v| number(v, significant))
}

/// A power of ten as `10ⁿ` (`1`, `10`, `100` for n = 0, 1, 2, as on log axes).
pub fn power_of_ten(exponent: i32) -> String {
    match exponent {
        0 => "1".into(),
        1 => "10".into(),
        2 => "100".into(),
        _ => format!("10{}", superscript(exponent)),
    }
}

/// `n` in superscript digits with a superscript minus.
pub fn superscript(n: i32) -> String {
    let digits: String = n
        .unsigned_abs()
        .to_string()
        .chars()
        .map(|c| SUPERSCRIPTS[c.to_digit(10).unwrap_or(0) as usize])
        .collect();
    if n < 0 {
        format!("⁻{digits}")
    } else {
        digits
    }
}

/// Reads a number as [`number`], [`decimals`] and [`power_of_ten`] write it (also ASCII `-` and
/// `e` notation). `None` for anything else: `500000.0` parses, `5e` or `1.2.3` do not.
pub fn parse(text: &str) -> Option<f64> {
    let text = text.trim().replace('−', "-");
    if let Some((mantissa, power)) = text.split_once("×10") {
        return Some(plain_number(mantissa)? * 10f64.powi(parse_superscript(power)?));
    }
    if let Some(power) = text.strip_prefix("10")
        && !power.is_empty()
        && power.chars().all(|c| c == '⁻' || SUPERSCRIPTS.contains(&c))
    {
        return Some(10f64.powi(parse_superscript(power)?));
    }
    plain_number(&text)
}

fn plain_number(text: &str) -> Option<f64> {
    let ok = !text.is_empty()
        && text
            .chars()
            .all(|c| c.is_ascii_digit() || matches!(c, '-' | '.' | 'e' | 'E' | '+'));
    ok.then(|| text.parse::<f64>().ok()).flatten()
}

fn parse_superscript(text: &str) -> Option<i32> {
    let (negative, digits) = match text.strip_prefix('⁻') {
        Some(rest) => (true, rest),
        None => (false, text),
    };
    if digits.is_empty() {
        return None;
    }
    let mut n: i32 = 0;
    for c in digits.chars() {
        let d = SUPERSCRIPTS.iter().position(|&s| s == c)? as i32;
        n = n.checked_mul(10)?.checked_add(d)?;
    }
    Some(if negative { -n } else { n })
}

/// `v` with `significant` significant digits in plain decimals, trailing zeros removed.
fn plain(v: f64, significant: usize) -> String {
    // The exponent after rounding to `significant` digits (9.996 → 1.00e1 has exponent 1).
    let scientific = format!("{v:.prec$e}", prec = significant - 1);
    let exponent: i32 = scientific
        .rsplit_once('e')
        .and_then(|(_, e)| e.parse().ok())
        .unwrap_or(0);
    let places = (significant as i32 - 1 - exponent).max(0) as usize;
    trim_zeros(format!("{v:.places$}"))
}

fn trim_zeros(text: String) -> String {
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

fn with_minus(text: &str) -> String {
    text.replacen('-', "−", 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_and_engineering_forms() {
        for (v, sig, text) in [
            (0.0, 3, "0"),
            (1.0, 3, "1"),
            (614.452, 5, "614.45"),
            (-0.258974, 5, "−0.25897"),
            (0.001, 2, "0.001"),
            (99_999.4, 3, "99999"),
            (123_456.0, 3, "123×10³"),
            (1.3312e-5, 3, "13.3×10⁻⁶"),
            (-4.2e-4, 2, "−420×10⁻⁶"),
            (999.96e6, 3, "1×10⁹"),
            (2.5e-14, 2, "25×10⁻¹⁵"),
            (f64::NAN, 3, "—"),
        ] {
            assert_eq!(number(v, sig), text, "{v}");
        }
    }

    /// What is written reads back to the value within the digits kept.
    #[test]
    fn written_numbers_parse_back() {
        for v in [
            1.3312e-5, -0.258974, 614.452, 123_456.0, -4.2e-4, 6450.0, 1e-9,
        ] {
            let back = parse(&number(v, 6)).unwrap();
            assert!((back - v).abs() <= 1e-5 * v.abs(), "{v} → {back}");
        }
        assert_eq!(parse(&power_of_ten(-3)), Some(1e-3));
        assert_eq!(parse("10²"), Some(100.0));
        assert_eq!(parse(&decimals(-2.50, 2)), Some(-2.5));
    }

    #[test]
    fn malformed_labels_do_not_parse() {
        for bad in ["", "1.2.3", "5e", "×10³", "10", "abc", "1×10", "--1"] {
            if bad == "10" {
                assert_eq!(parse(bad), Some(10.0));
                continue;
            }
            assert_eq!(parse(bad), None, "{bad}");
        }
    }

    #[test]
    fn decimals_trim_and_no_negative_zero() {
        assert_eq!(decimals(2.5000, 3), "2.5");
        assert_eq!(decimals(-0.0001, 2), "0");
        assert_eq!(decimals(-3.0, 1), "−3");
    }
}
