//! Numbers in messages: ~6 significant digits, never a 300-digit expansion.

/// `x` in a short readable form for messages and tables: 6 significant digits, plain notation
/// for `1e-3 <= |x| < 1e6` (trailing zeros trimmed), otherwise scientific (`1.5e-7`,
/// `1e300`); `0`, `NaN`, `inf`, `-inf` as Rust prints them.
pub fn fmt_num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let a = x.abs();
    if (1e-3..1e6).contains(&a) {
        let digits = (5 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{x:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{x:.5e}");
        match s.split_once('e') {
            Some((m, e)) if m.contains('.') => format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.')),
            _ => s,
        }
    }
}

/// A number that displays through [`fmt_num`] (for `format!` and error attributes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&fmt_num(self.0))
    }
}

/// Digits (and a decimal point) beyond which a number in a message is a raw float expansion.
pub const LONG_NUMBER_CHARS: usize = 20;

/// `msg` with every number written with more than [`LONG_NUMBER_CHARS`] digits (Rust's plain
/// `{}` of 1e300 or 1e-300: 301 digits) rewritten by [`fmt_num`]; everything else as it is. The
/// net under the messages a user reads (a script's error, the CLI's error): the sources format
/// their numbers with [`Num`], this catches one that does not. A number is a maximal run of
/// digits with at most one `.` and an optional exponent, not preceded by a letter, digit or `_`
/// (so names like `x1234…` stay).
pub fn shorten_long_numbers(msg: &str) -> String {
    let b = msg.as_bytes();
    let mut out = String::with_capacity(msg.len());
    let (mut i, mut copied) = (0, 0);
    while i < b.len() {
        let starts = b[i].is_ascii_digit() && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if !starts {
            i += 1;
            continue;
        }
        let mut j = i;
        let mut dot = false;
        while j < b.len()
            && (b[j].is_ascii_digit() || (b[j] == b'.' && !dot && j + 1 < b.len() && b[j + 1].is_ascii_digit()))
        {
            dot |= b[j] == b'.';
            j += 1;
        }
        let mantissa_end = j;
        if j + 1 < b.len() && b[j] == b'e' {
            let k = j + 1 + usize::from(b[j + 1] == b'-');
            if k < b.len() && b[k].is_ascii_digit() {
                j = k;
                while j < b.len() && b[j].is_ascii_digit() {
                    j += 1;
                }
            }
        }
        let long = mantissa_end - i > LONG_NUMBER_CHARS;
        match msg[i..j].parse::<f64>() {
            Ok(x) if long => {
                out.push_str(&msg[copied..i]);
                out.push_str(&fmt_num(x));
                copied = j;
            }
            _ => {}
        }
        i = j.max(i + 1);
    }
    out.push_str(&msg[copied..]);
    out
}

/// Characters of user text a message echoes at most ([`clip_text`]).
pub const MAX_ECHO_CHARS: usize = 200;

/// `s` cut to at most `max` characters for a message, the cut marked with
/// `... (N characters)`, so a 50 MB name or log line is never echoed whole.
pub fn clip_text(s: &str, max: usize) -> String {
    match s.char_indices().nth(max) {
        None => s.to_string(),
        Some((i, _)) => format!("{}... ({} characters)", &s[..i], s.chars().count()),
    }
}

#[cfg(test)]
mod tests {
    use super::{fmt_num, shorten_long_numbers};

    #[test]
    fn long_float_expansions_in_a_message_are_shortened_and_nothing_else_changes() {
        let big = format!("q = {} is out", 1e300);
        assert_eq!(shorten_long_numbers(&big), "q = 1e300 is out");
        let tiny = format!("t = -{} s; h = {}", 1e-300, 2.5e-25);
        assert_eq!(shorten_long_numbers(&tiny), "t = -1e-300 s; h = 2.5e-25");
        let kept =
            "a.rhai:12:7: x123456789012345678901234 = 0.30000000000000004 at run_000000000000000000000001.csv, 1e300";
        assert_eq!(shorten_long_numbers(kept), kept);
        assert_eq!(shorten_long_numbers("1.5. 2"), "1.5. 2");
        assert_eq!(shorten_long_numbers(""), "");
        assert_eq!(shorten_long_numbers("ünï 100000000000000000000000 €"), "ünï 1e23 €");
    }

    #[test]
    fn numbers_in_messages_have_about_six_significant_digits() {
        assert_eq!(fmt_num(1e300), "1e300");
        assert_eq!(fmt_num(-1.234567891e300), "-1.23457e300");
        assert_eq!(fmt_num(1.5e-7), "1.5e-7");
        assert_eq!(fmt_num(0.1 + 0.2), "0.3");
        assert_eq!(fmt_num(2.18693e-3), "0.00218693");
        assert_eq!(fmt_num(-1.0), "-1");
        assert_eq!(fmt_num(123456.789), "123457");
        assert_eq!(fmt_num(f64::NAN), "NaN");
        assert_eq!(fmt_num(f64::NEG_INFINITY), "-inf");
        assert!(format!("{}", super::Num(1e300)).len() < 10);
    }

    #[test]
    fn long_user_text_is_clipped_with_its_length() {
        use super::clip_text;
        assert_eq!(clip_text("abc", 5), "abc");
        let long = "é".repeat(300);
        let c = clip_text(&long, 200);
        assert!(c.starts_with(&"é".repeat(200)) && c.ends_with("... (300 characters)"), "{c}");
    }
}
