//! Command-line plumbing shared by the subcommands: bounded numeric options (the bound is in the
//! error), duplicate checks, printing to a stdout that may be closed or full, and printing an
//! error chain with each cause once.

use std::io::Write;

/// A value parser for a number in `[lo, hi]` (`unit` shown in the error): clap prints
/// `invalid value 'X' for '--opt <V>': must be a number in [lo, hi] unit` once and exits 2.
pub fn f64_in(lo: f64, hi: f64, unit: &'static str) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync {
    move |s: &str| {
        let x: f64 = s.trim().parse().map_err(|_| format!("'{s}' is not a number; allowed: [{lo}, {hi}] {unit}"))?;
        if x.is_finite() && (lo..=hi).contains(&x) {
            Ok(x)
        } else {
            Err(format!("{} is out of range; allowed: [{lo}, {hi}] {unit}", torsion_core::fmt_num(x)))
        }
    }
}

/// A value parser for a number in `(0, hi]` (`unit` shown in the error).
pub fn positive_f64(hi: f64, unit: &'static str) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync {
    move |s: &str| {
        let x: f64 = s.trim().parse().map_err(|_| format!("'{s}' is not a number; allowed: (0, {hi}] {unit}"))?;
        if x.is_finite() && x > 0.0 && x <= hi {
            Ok(x)
        } else {
            Err(format!("{} is out of range; allowed: (0, {hi}] {unit}", torsion_core::fmt_num(x)))
        }
    }
}

/// A value parser for an integer in `[lo, hi]`.
pub fn u64_in(lo: u64, hi: u64) -> impl Fn(&str) -> Result<u64, String> + Clone + Send + Sync {
    move |s: &str| {
        let t = s.trim();
        match t.parse::<u64>() {
            Ok(x) if (lo..=hi).contains(&x) => Ok(x),
            Ok(_) => Err(format!("{t} is out of range; allowed: an integer in [{lo}, {hi}]")),
            Err(_) => Err(format!("'{s}' is not an integer in [{lo}, {hi}]")),
        }
    }
}

/// A value parser for a `usize` in `[lo, hi]`.
pub fn usize_in(lo: usize, hi: usize) -> impl Fn(&str) -> Result<usize, String> + Clone + Send + Sync {
    let p = u64_in(lo as u64, hi as u64);
    move |s: &str| p(s).map(|x| x as usize)
}

/// An error when `values` (of option `opt`) repeats one, compared by `key`.
pub fn no_duplicates<T, K: PartialEq + std::fmt::Display>(
    opt: &str,
    values: &[T],
    key: impl Fn(&T) -> K,
) -> anyhow::Result<()> {
    for (i, v) in values.iter().enumerate() {
        let k = key(v);
        if values[..i].iter().any(|w| key(w) == k) {
            anyhow::bail!("{opt}: '{k}' is given more than once; give each at most once");
        }
    }
    Ok(())
}

/// The cross-option checks of `torsion sweep`: each controller once (`ip` and `m-ip` are the
/// same after normalizing), `--q-min <= --q-max`.
pub fn check_sweep_args(controllers: &[String], q_min: f64, q_max: f64) -> anyhow::Result<()> {
    no_duplicates("--controllers", controllers, |c| {
        let c = c.trim().to_ascii_lowercase();
        if c == "m-ip" {
            "mip".to_string()
        } else {
            c
        }
    })?;
    if q_min > q_max {
        anyhow::bail!("--q-min {q_min} is greater than --q-max {q_max}; need q-min <= q-max");
    }
    Ok(())
}

/// Standard output was closed (a broken pipe): the CLI stops quietly.
#[derive(Debug)]
pub struct StdoutClosed;

impl std::fmt::Display for StdoutClosed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("standard output was closed")
    }
}

impl std::error::Error for StdoutClosed {}

/// Write `text` to standard output: a closed pipe is [`StdoutClosed`], any other failure
/// (e.g. a full disk) an error naming standard output.
pub fn print(text: &str) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(StdoutClosed.into()),
        Err(e) => Err(anyhow::anyhow!("cannot write to standard output: {e}")),
    }
}

/// The text of an error and its causes, each cause once: a cause whose text the message so far
/// already contains (an error that formats its source into its own message, or a transparent
/// wrapper) is skipped. A raw float expansion in it is shortened (`torsion_core::shorten_long_numbers`).
pub fn error_text(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let c = cause.to_string();
        if c.is_empty() || text.contains(&c) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&c);
    }
    torsion_core::shorten_long_numbers(&text)
}

/// Make writing to a closed or full stdout/stderr from anywhere (e.g. `print!` in a subcommand)
/// end the process cleanly instead of panicking with exit code 101: a broken pipe exits 0
/// quietly, another write failure prints one line on stderr (if it can) and exits 1.
pub fn install_print_failure_hook() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if msg.starts_with("failed printing to std") {
            if msg.contains("Broken pipe") {
                std::process::exit(0);
            }
            let why = msg.split_once(": ").map_or(msg, |(_, w)| w);
            let _ = writeln!(std::io::stderr(), "error: cannot write to standard output or error: {why}");
            std::process::exit(1);
        }
        default(info)
    }));
}

/// Write `rec` as the CSV `csv` for a command (`demo`, `simulate`): its folder is created, an
/// existing file is replaced only when that folder's manifest lists it (torsion wrote it,
/// [`torsion_core::output`]), and the file is added to the manifest.
pub fn write_recording(rec: &torsion_master::Recorder, csv: &std::path::Path) -> anyhow::Result<()> {
    let dir = match csv.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    torsion_core::output::output_dir(&dir)?;
    rec.write_csv(csv)?;
    let name = csv.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    torsion_core::output::add_to_manifest(&dir, &[name])?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_error_chain_prints_each_cause_once() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "No such file or directory (os error 2)");
        #[derive(Debug)]
        struct Outer(std::io::Error);
        impl std::fmt::Display for Outer {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "/proc/x: {}", self.0)
            }
        }
        impl std::error::Error for Outer {
            fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
                Some(&self.0)
            }
        }
        let e = anyhow::Error::new(Outer(io)).context("cannot create the output folder");
        assert_eq!(format!("{e:#}").matches("No such file").count(), 2, "anyhow's own chain repeats it");
        let t = error_text(&e);
        assert_eq!(t, "cannot create the output folder: /proc/x: No such file or directory (os error 2)");
    }

    #[test]
    fn bounded_parsers_name_the_range() {
        let p = positive_f64(3600.0, "s");
        assert_eq!(p("2.5"), Ok(2.5));
        for bad in ["-1", "0", "1e12", "nan", "inf"] {
            let e = p(bad).unwrap_err();
            assert!(e.contains("(0, 3600] s"), "{bad}: {e}");
        }
        assert!(p("1e300").unwrap_err().starts_with("1e300 is out of range"), "6 significant digits");
        let u = u64_in(1, 100);
        assert_eq!(u("7"), Ok(7));
        assert!(u("0").unwrap_err().contains("[1, 100]"));
        assert!(u("-3").unwrap_err().contains("not an integer in [1, 100]"));
        assert!(no_duplicates("--controllers", &["ip", "mip", "ip"], |s| s.to_string()).is_err());
        assert!(no_duplicates("--controllers", &["ip", "mip"], |s| s.to_string()).is_ok());
    }
}
