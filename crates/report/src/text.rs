//! Number and text formatting shared by the text formats.

use bogieval_compare::{GroupComparison, Judgement};
use bogieval_core::config::{FilterKind, Scaling};

/// `v` with `decimals` decimals; "n/a" for a non-finite value.
pub fn fix(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:.decimals$}")
    } else {
        "n/a".to_string()
    }
}

/// `v` with a sign always shown ("+4.2", "-83.3").
pub fn signed(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:+.decimals$}")
    } else {
        "n/a".to_string()
    }
}

/// An optional value with `decimals` decimals, or "n/a".
pub fn opt(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "n/a".to_string(), |v| fix(v, decimals))
}

/// A range "lo-hi" with `decimals` decimals.
pub fn range(lo: f64, hi: f64, decimals: usize) -> String {
    format!("{}-{}", fix(lo, decimals), fix(hi, decimals))
}

pub fn yes_no(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

/// Escape text from inputs (file names, reasons) for Markdown: characters that would start
/// emphasis, code, links, HTML or break a table cell get a backslash; newlines become spaces.
pub fn md(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '\\' | '`' | '*' | '_' | '[' | ']' | '<' | '>' | '|' | '#' | '!' => {
                out.push('\\');
                out.push(ch);
            }
            '\n' | '\r' => out.push(' '),
            _ => out.push(ch),
        }
    }
    out
}

/// Escape text for HTML element content and double-quoted attribute values.
pub fn html(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(ch),
        }
    }
    out
}

/// The scaling in words.
pub fn scaling_words(s: Scaling) -> &'static str {
    match s {
        Scaling::Peak => {
            "peak (eq. 5: the largest |eta| over the synthesised length equals eta_adm)"
        }
        Scaling::Sigma => "sigma (eq. 3 alone: the 3-25 m standard deviation equals the UIC sigma)",
    }
}

/// The filter in words.
pub fn filter_words(kind: FilterKind, order: usize, band_rule: &str) -> String {
    match kind {
        FilterKind::Butterworth => format!(
            "Butterworth, order-{order} high-pass and order-{order} low-pass, forward and \
             backward (zero phase); band {band_rule}"
        ),
        FilterKind::Fft => format!("ideal FFT band-pass; band {band_rule}"),
    }
}

/// "25 sequences at 116.2-117.8 km/h (mean 117.0 km/h), band 0.27-10.83 Hz".
pub fn group_summary(g: &GroupComparison) -> String {
    format!(
        "{} sequence{} at {} km/h (mean {} km/h), band {} Hz",
        g.n_sequences,
        if g.n_sequences == 1 { "" } else { "s" },
        range(g.speed_min_kmh, g.speed_max_kmh, 1),
        fix(g.speed_kmh, 1),
        range(g.band.lo_hz, g.band.hi_hz, 2),
    )
}

/// "judged" or "not judged: <reason>".
pub fn judgement_words(j: &Judgement) -> String {
    match j {
        Judgement::Judged => "judged".to_string(),
        Judgement::NotJudged { reason } => format!("not judged: {reason}"),
    }
}

/// "10" or "12.5": a percentage limit without trailing zeros.
pub fn trim_num(v: f64) -> String {
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping() {
        assert_eq!(md("a|b*c_d`e"), "a\\|b\\*c\\_d\\`e");
        assert_eq!(
            html("<script>\"x\" & 'y'</script>"),
            "&lt;script&gt;&quot;x&quot; &amp; &#39;y&#39;&lt;/script&gt;"
        );
        assert_eq!(signed(4.16667, 1), "+4.2");
        assert_eq!(fix(f64::NAN, 2), "n/a");
        assert_eq!(trim_num(10.0), "10");
        assert_eq!(trim_num(12.5), "12.5");
    }
}
