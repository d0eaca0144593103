//! Number formatting for people (the HTML and the figures) and for machines (the CSV tables).
//!
//! People get a fixed, sensible precision per quantity and a true minus sign (U+2212);
//! machines get the shortest text that reads back as the same `f64`.

use crate::data::Printed;

/// The minus sign used in text for people.
pub const MINUS: char = '\u{2212}';

/// Replace a leading ASCII hyphen (from Rust's formatting) by a true minus sign.
fn with_minus(text: String) -> String {
    match text.strip_prefix('-') {
        Some(rest) => format!("{MINUS}{rest}"),
        None => text,
    }
}

/// `n` with a comma every three digits (20,000).
pub fn thousands(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (k, c) in digits.chars().enumerate() {
        if k > 0 && (digits.len() - k).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// `n` as an English ordinal: 1st, 2nd, 3rd, 4th, 11th-13th, 21st, 23rd, 111th.
pub fn ordinal(n: usize) -> String {
    let suffix = match (n % 10, n % 100) {
        (_, 11..=13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{n}{suffix}")
}

/// `x` with `decimals` decimals; `-0.00` is shown as `0.00`.
pub fn fixed(x: f64, decimals: usize) -> String {
    if !x.is_finite() {
        return "n/a".to_string();
    }
    let text = format!("{x:.decimals$}");
    if text
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        return text.trim_start_matches('-').to_string();
    }
    with_minus(text)
}

/// `x` with an explicit sign (`+0.25`, `−0.48`).
pub fn signed(x: f64, decimals: usize) -> String {
    let text = fixed(x, decimals);
    if text.starts_with(MINUS) || text.trim_start_matches(['0', '.']).is_empty() {
        text
    } else {
        format!("+{text}")
    }
}

/// A fraction shown as a signed percentage (`-0.1` -> `−10.0 %`).
pub fn percent(fraction: f64, decimals: usize) -> String {
    format!("{}\u{202f}%", signed(100.0 * fraction, decimals))
}

const SUPERSCRIPTS: [char; 10] = [
    '\u{2070}', '\u{b9}', '\u{b2}', '\u{b3}', '\u{2074}', '\u{2075}', '\u{2076}', '\u{2077}',
    '\u{2078}', '\u{2079}',
];

/// `x` to `digits` significant digits; below 1e-3 or from 1e6 on as `a.bc × 10ⁿ`.
pub fn sig(x: f64, digits: usize) -> String {
    let digits = digits.max(1);
    if !x.is_finite() {
        return "n/a".to_string();
    }
    if x == 0.0 {
        return "0".to_string();
    }
    let magnitude = x.abs().log10().floor() as i32;
    if !(-3..6).contains(&magnitude) {
        let text = format!("{:.*e}", digits - 1, x);
        let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
        let exponent: i32 = exponent.parse().unwrap_or(0);
        let mut power = String::new();
        if exponent < 0 {
            power.push('\u{207b}');
        }
        for d in exponent.unsigned_abs().to_string().chars() {
            let index = d.to_digit(10).unwrap_or(0) as usize;
            power.push(SUPERSCRIPTS[index]);
        }
        return format!("{} \u{d7} 10{power}", with_minus(mantissa.to_string()));
    }
    let decimals = (digits as i32 - 1 - magnitude).max(0) as usize;
    fixed(x, decimals)
}

/// `x` to at most `digits` significant digits without trailing zeros (`0.0180` -> `0.018`,
/// `2.500 × 10⁻⁴` -> `2.5 × 10⁻⁴`): for values whose precision is not a measurement's.
pub fn compact(x: f64, digits: usize) -> String {
    let text = sig(x, digits);
    let (number, rest) = match text.find(' ') {
        Some(i) => text.split_at(i),
        None => (text.as_str(), ""),
    };
    let number = if number.contains('.') {
        number.trim_end_matches('0').trim_end_matches('.')
    } else {
        number
    };
    format!("{number}{rest}")
}

/// A printed number exactly as printed (`16.420` stays `16.420`).
pub fn printed(p: Printed) -> String {
    fixed(p.value, p.decimals.min(17) as usize)
}

/// An optional number, formatted, or an em dash.
pub fn opt(x: Option<f64>, f: impl Fn(f64) -> String) -> String {
    x.map(f).unwrap_or_else(|| "\u{2014}".to_string())
}

/// A duration in s as `1 h 02 min 03 s`, `4 min 05 s` or `12.3 s`.
pub fn duration(seconds: f64) -> String {
    if !seconds.is_finite() || seconds < 0.0 {
        return "n/a".to_string();
    }
    if seconds < 60.0 {
        return format!("{seconds:.1} s");
    }
    let total = seconds.round() as u64;
    let (h, m, s) = (total / 3600, total / 60 % 60, total % 60);
    if h > 0 {
        format!("{h} h {m:02} min {s:02} s")
    } else {
        format!("{m} min {s:02} s")
    }
}

/// A number for a CSV cell: the shortest text that reads back as the same value.
pub fn csv_num(x: f64) -> String {
    format!("{x}")
}

/// An optional number for a CSV cell (empty when absent).
pub fn csv_opt(x: Option<f64>) -> String {
    x.map(csv_num).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    //! Formatting pinned by example.

    use super::*;

    #[test]
    fn fixed_signed_percent() {
        assert_eq!(fixed(26.304, 2), "26.30");
        assert_eq!(fixed(-0.484286, 2), "\u{2212}0.48");
        assert_eq!(fixed(-0.001, 2), "0.00");
        assert_eq!(signed(0.25, 2), "+0.25");
        assert_eq!(signed(-0.25, 2), "\u{2212}0.25");
        assert_eq!(signed(0.0, 2), "0.00");
        assert_eq!(percent(-0.1, 1), "\u{2212}10.0\u{202f}%");
        assert_eq!(fixed(f64::NAN, 2), "n/a");
    }

    #[test]
    fn ordinals() {
        let got: Vec<String> = [
            1, 2, 3, 4, 11, 12, 13, 21, 22, 23, 28, 78, 101, 111, 112, 113,
        ]
        .into_iter()
        .map(ordinal)
        .collect();
        let want = [
            "1st", "2nd", "3rd", "4th", "11th", "12th", "13th", "21st", "22nd", "23rd", "28th",
            "78th", "101st", "111th", "112th", "113th",
        ];
        assert_eq!(got, want);
    }

    #[test]
    fn significant_digits() {
        assert_eq!(sig(6.86, 3), "6.86");
        assert_eq!(sig(0.018, 3), "0.0180");
        assert_eq!(sig(2330.0, 4), "2330");
        assert_eq!(sig(123456.0, 3), "123456");
        assert_eq!(sig(2.0e10, 3), "2.00 \u{d7} 10\u{b9}\u{2070}");
        assert_eq!(sig(-4.5e-5, 2), "\u{2212}4.5 \u{d7} 10\u{207b}\u{2075}");
        assert_eq!(sig(0.0, 3), "0");
        assert_eq!(compact(0.018, 4), "0.018");
        assert_eq!(compact(25.0, 4), "25");
        assert_eq!(compact(2.5e-4, 4), "2.5 \u{d7} 10\u{207b}\u{2074}");
        assert_eq!(compact(0.2127, 4), "0.2127");
    }

    #[test]
    fn printed_durations_and_csv() {
        assert_eq!(printed(Printed::new(16.42, 3)), "16.420");
        assert_eq!(printed(Printed::new(0.99, 2)), "0.99");
        assert_eq!(duration(12.34), "12.3 s");
        assert_eq!(duration(245.0), "4 min 05 s");
        assert_eq!(duration(3723.0), "1 h 02 min 03 s");
        assert_eq!(csv_num(0.1 + 0.2), "0.30000000000000004");
        assert_eq!(csv_opt(None), "");
        assert_eq!(opt(None, |x| fixed(x, 1)), "\u{2014}");
        assert_eq!(
            [0, 999, 1000, 20_000, 1_234_567].map(thousands),
            ["0", "999", "1,000", "20,000", "1,234,567"]
        );
    }
}
