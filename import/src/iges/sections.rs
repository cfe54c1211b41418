//! The fixed 80-column records of an IGES file, split into the Start (S), Global (G),
//! Directory Entry (D), Parameter Data (P) and Terminate (T) sections.
//!
//! Columns 1-72 hold data, column 73 the section letter, columns 74-80 the sequence number.
//! Lines may end in LF or CRLF (or be plain 80-byte records with no line breaks). The file is
//! read as bytes (Latin-1), so non-UTF-8 start sections do not fail.

use std::path::Path;

use crate::ImportError;

/// One record: its 1-based line in the file and its data columns (1-72).
#[derive(Clone, Debug)]
pub struct Record {
    pub line: usize,
    pub data: Vec<u8>,
}

#[derive(Clone, Debug, Default)]
pub struct Sections {
    pub start: Vec<Record>,
    pub global: Vec<Record>,
    pub directory: Vec<Record>,
    pub parameter: Vec<Record>,
    pub terminate: Option<Record>,
    /// Non-fatal oddities (sequence numbers out of order), as `(line, message)`.
    pub notes: Vec<(usize, String)>,
}

/// The lines of `bytes`: split at LF (a trailing CR removed), or at CR alone, or into
/// 80-byte records when there is no line break at all.
pub fn split_lines(bytes: &[u8]) -> Vec<&[u8]> {
    if bytes.contains(&b'\n') {
        bytes.split(|&b| b == b'\n').map(|l| l.strip_suffix(b"\r").unwrap_or(l)).collect()
    } else if bytes.contains(&b'\r') {
        bytes.split(|&b| b == b'\r').collect()
    } else {
        bytes.chunks(80).collect()
    }
}

fn section_rank(letter: u8) -> Option<usize> {
    b"SGDPT".iter().position(|&c| c == letter)
}

/// Splits the file into its sections and checks the T section's record counts.
pub fn split_sections(bytes: &[u8], file: &Path) -> Result<Sections, ImportError> {
    let mut s = Sections::default();
    let mut rank = 0;
    let mut last_line = 0;
    let lines = split_lines(bytes);
    let final_line = lines.iter().rposition(|l| !l.iter().all(|b| b.is_ascii_whitespace())).unwrap_or(0) + 1;
    for (k, raw) in lines.into_iter().enumerate() {
        let line = k + 1;
        if raw.iter().all(|b| b.is_ascii_whitespace()) {
            continue;
        }
        last_line = line;
        if s.terminate.is_some() {
            continue; // anything after T is ignored
        }
        if raw.len() < 73 {
            let what = if line == final_line { "truncated file: the last record" } else { "record" };
            let msg =
                format!("{what} is {} columns long; IGES records have 80, the section letter in column 73", raw.len());
            return Err(ImportError::at(file, line, msg));
        }
        let letter = raw[72];
        if letter == b'C' || letter == b'B' {
            let msg = "compressed or binary IGES (section letter `C`/`B`) is not supported";
            return Err(ImportError::at(file, line, msg));
        }
        let Some(r) = section_rank(letter) else {
            let msg = format!("column 73 is `{}`, not a section letter S, G, D, P or T", letter as char);
            return Err(ImportError::at(file, line, msg));
        };
        if r < rank {
            let msg = format!("section {} after a later section: the order must be S, G, D, P, T", letter as char);
            return Err(ImportError::at(file, line, msg));
        }
        rank = r;
        let record = Record { line, data: raw[..72].to_vec() };
        let seq_text = String::from_utf8_lossy(&raw[73..raw.len().min(80)]).trim().to_string();
        let list = match letter {
            b'S' => &mut s.start,
            b'G' => &mut s.global,
            b'D' => &mut s.directory,
            b'P' => &mut s.parameter,
            _ => {
                s.terminate = Some(Record { line, data: raw[..raw.len().min(80)].to_vec() });
                continue;
            }
        };
        let expected = list.len() + 1;
        if seq_text.parse::<usize>().ok() != Some(expected) {
            s.notes.push((line, format!("sequence number `{seq_text}`, expected {expected}")));
        }
        list.push(record);
    }
    let Some(t) = &s.terminate else {
        let msg = "truncated file: it ends without the T (terminate) section";
        return Err(ImportError::at(file, last_line.max(1), msg));
    };
    check_counts(&s, t, file)?;
    if s.directory.len() % 2 != 0 {
        let line = s.directory.last().map_or(t.line, |r| r.line);
        return Err(ImportError::at(file, line, "the D section has an odd number of records (two per entry)"));
    }
    Ok(s)
}

/// The T record holds `S0000001G0000004D0000010P0000012`: each section's record count.
fn check_counts(s: &Sections, t: &Record, file: &Path) -> Result<(), ImportError> {
    let actual = [('S', s.start.len()), ('G', s.global.len()), ('D', s.directory.len()), ('P', s.parameter.len())];
    for (k, (letter, count)) in actual.into_iter().enumerate() {
        let field = t.data.get(8 * k..8 * k + 8).unwrap_or(&[]);
        let text = String::from_utf8_lossy(field);
        // Split on bytes: a damaged file may hold any bytes here, not only ASCII.
        let (l, n) = field.split_at(field.len().min(1));
        let stated = std::str::from_utf8(n)
            .ok()
            .and_then(|n| n.trim().parse::<usize>().ok())
            .filter(|_| l.eq_ignore_ascii_case(&[letter as u8]));
        match stated {
            Some(n) if n == count => {}
            Some(n) => {
                let msg = format!(
                    "the T section says the {letter} section has {n} records, the file has {count} \
                     (truncated or damaged file)"
                );
                return Err(ImportError::at(file, t.line, msg));
            }
            None => {
                let msg = format!("the T section's {letter} count `{text}` is not `{letter}` and a number");
                return Err(ImportError::at(file, t.line, msg));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(data: &str, letter: char, seq: usize) -> String {
        format!("{data:<72}{letter}{seq:>7}")
    }

    #[test]
    fn splits_lf_crlf_and_bare_records() {
        let lines = [rec("hello", 'S', 1), rec("1H,,1H;;", 'G', 1), rec("S      1G      1D      0P      0", 'T', 1)];
        for sep in ["\n", "\r\n", "\r", ""] {
            let text = lines.join(sep) + sep;
            let s = split_sections(text.as_bytes(), Path::new("x.igs")).expect("parses");
            assert_eq!((s.start.len(), s.global.len(), s.directory.len()), (1, 1, 0), "sep {sep:?}");
            assert_eq!(s.global[0].line, 2);
            assert!(s.notes.is_empty());
        }
    }

    #[test]
    fn truncated_and_bad_counts_name_the_line() {
        let text = [rec("hello", 'S', 1), rec("1H,,1H;;", 'G', 1)].join("\n");
        let e = split_sections(text.as_bytes(), Path::new("t.igs")).expect_err("no T").to_string();
        assert!(e.starts_with("t.igs:2: truncated file"), "{e}");
        let text =
            [rec("hello", 'S', 1), rec("1H,,1H;;", 'G', 1), rec("S0000001G0000002D0000000P0000000", 'T', 1)].join("\n");
        let e = split_sections(text.as_bytes(), Path::new("t.igs")).expect_err("count").to_string();
        assert!(e.starts_with("t.igs:3: the T section says the G section has 2 records"), "{e}");
        let e = split_sections(b"short line\n", Path::new("t.igs")).expect_err("short").to_string();
        assert!(e.starts_with("t.igs:1: truncated file: the last record is 10 columns"), "{e}");
    }
}
