//! How much memory a load or build may take, checked before it allocates: the limit is
//! `FREEFORM_MEMORY_LIMIT` if set, else what the kernel says is available.

/// The environment variable that sets the limit: bytes, or a number with `K`, `M` or `G`.
pub const LIMIT_VAR: &str = "FREEFORM_MEMORY_LIMIT";

/// A request over the limit, or an unreadable limit.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct MemoryError(pub String);

/// Where the limit came from, for the message.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Source {
    Setting,
    Available,
}

/// The bytes a load or build may take, and where that figure comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limit {
    pub bytes: u64,
    source: Source,
}

impl Limit {
    /// `FREEFORM_MEMORY_LIMIT`, else Linux's `MemAvailable`; `None` when neither says.
    pub fn current() -> Result<Option<Limit>, MemoryError> {
        if let Ok(text) = std::env::var(LIMIT_VAR) {
            return parse_bytes(&text).map(|bytes| Some(Limit { bytes, source: Source::Setting })).ok_or_else(|| {
                MemoryError(format!("{LIMIT_VAR}=`{text}` is not a size (bytes, or a number with K, M or G)"))
            });
        }
        Ok(available().map(|bytes| Limit { bytes, source: Source::Available }))
    }

    /// `Ok` if `need` bytes fit; else the error `{what} needs about X GB, ...`.
    pub fn check(&self, need: u64, what: impl FnOnce() -> String) -> Result<(), MemoryError> {
        if need <= self.bytes {
            return Ok(());
        }
        let gb = |b: u64| {
            if b < 1_000_000_000 { format!("{:.0} MB", b as f64 / 1e6) } else { format!("{:.2} GB", b as f64 / 1e9) }
        };
        let limit = match self.source {
            Source::Setting => format!("{LIMIT_VAR} allows {}", gb(self.bytes)),
            Source::Available => format!("this machine has {} available", gb(self.bytes)),
        };
        Err(MemoryError(format!("{} needs about {}; {limit}", what(), gb(need))))
    }
}

/// Checks `need` bytes against the current limit (no limit known: fits).
pub fn check(need: u64, what: impl FnOnce() -> String) -> Result<(), MemoryError> {
    match Limit::current()? {
        Some(l) => l.check(need, what),
        None => Ok(()),
    }
}

/// The memory the kernel says is available (Linux `/proc/meminfo`), if it says.
fn available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// `123`, `1.5G`, `200M`, `64K` (powers of 1024; a trailing `B` or `iB` allowed).
fn parse_bytes(text: &str) -> Option<u64> {
    let t = text.trim().to_ascii_uppercase();
    let t = t.strip_suffix("IB").or_else(|| t.strip_suffix('B')).unwrap_or(&t);
    let (num, scale) = match t.chars().last()? {
        'K' => (&t[..t.len() - 1], 1u64 << 10),
        'M' => (&t[..t.len() - 1], 1 << 20),
        'G' => (&t[..t.len() - 1], 1 << 30),
        'T' => (&t[..t.len() - 1], 1 << 40),
        _ => (t, 1),
    };
    let x: f64 = num.trim().parse().ok()?;
    (x.is_finite() && x >= 0.0 && x * (scale as f64) < u64::MAX as f64).then_some((x * scale as f64) as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_and_without_units() {
        assert_eq!(parse_bytes("123"), Some(123));
        assert_eq!(parse_bytes("64K"), Some(64 << 10));
        assert_eq!(parse_bytes(" 1.5G "), Some(3 << 29));
        assert_eq!(parse_bytes("200MB"), Some(200 << 20));
        assert_eq!(parse_bytes("2GiB"), Some(2 << 30));
        for bad in ["", "G", "-1G", "nan", "1e30T", "12Q"] {
            assert_eq!(parse_bytes(bad), None, "{bad}");
        }
    }

    #[test]
    fn a_request_over_the_limit_says_what_needs_how_much() {
        let l = Limit { bytes: 2_000_000_000, source: Source::Setting };
        assert!(l.check(2_000_000_000, || unreachable!()).is_ok());
        let e = l.check(3_500_000_000, || "the scene".into()).expect_err("over");
        assert_eq!(e.0, "the scene needs about 3.50 GB; FREEFORM_MEMORY_LIMIT allows 2.00 GB");
        let l = Limit { bytes: 20_000_000, source: Source::Available };
        let e = l.check(25_300_000, || "the image".into()).expect_err("over");
        assert_eq!(e.0, "the image needs about 25 MB; this machine has 20 MB available");
    }
}
