//! Small helpers shared by the line-based text formats: numbered lines, numbers that must
//! be finite, 1-based indices.

use std::path::Path;

use glam::DVec3;

use crate::error::ImportError;

/// The non-blank lines of `text`, trimmed, with their 1-based line numbers.
pub(crate) fn content_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines().enumerate().map(|(i, l)| (i + 1, l.trim())).filter(|(_, l)| !l.is_empty())
}

/// The number of the last non-blank line (1 for an empty text): where "the file ends here"
/// errors point.
pub(crate) fn last_line(text: &str) -> usize {
    content_lines(text).last().map_or(1, |(n, _)| n)
}

/// A finite floating-point number; `what` names the field in the message.
pub(crate) fn parse_f64(tok: &str, file: &Path, line: usize, what: &str) -> Result<f64, ImportError> {
    match tok.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(ImportError::at(file, line, format!("{what} `{tok}` is not a finite number"))),
        Err(_) => Err(ImportError::at(file, line, format!("{what} `{tok}` is not a number"))),
    }
}

/// Three finite numbers as a point.
pub(crate) fn parse_vec3(toks: &[&str], file: &Path, line: usize, what: &str) -> Result<DVec3, ImportError> {
    if toks.len() != 3 {
        return Err(ImportError::at(file, line, format!("{what}: expected 3 numbers, found {} fields", toks.len())));
    }
    Ok(DVec3::new(
        parse_f64(toks[0], file, line, what)?,
        parse_f64(toks[1], file, line, what)?,
        parse_f64(toks[2], file, line, what)?,
    ))
}

/// A non-negative integer (a count or a number label).
pub(crate) fn parse_count(tok: &str, file: &Path, line: usize, what: &str) -> Result<usize, ImportError> {
    tok.parse::<usize>()
        .map_err(|_| ImportError::at(file, line, format!("{what} `{tok}` is not a non-negative integer")))
}

/// Checks a 1-based index against `len` items and makes it 0-based.
pub(crate) fn check_index(i: usize, len: usize, file: &Path, line: usize, what: &str) -> Result<usize, ImportError> {
    if i == 0 {
        return Err(ImportError::at(file, line, format!("{what} 0: indices start at 1")));
    }
    if i > len {
        return Err(ImportError::at(file, line, format!("{what} {i} is out of range: there are {len}")));
    }
    Ok(i - 1)
}

/// Fields separated by commas (with optional spaces) or, without commas, by whitespace.
/// Empty fields (`1,,2`) are kept, so that they are reported.
pub(crate) fn fields(line: &str) -> Vec<&str> {
    if line.contains(',') { line.split(',').map(str::trim).collect() } else { line.split_whitespace().collect() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_and_indices() {
        let f = Path::new("x.txt");
        assert_eq!(parse_f64("-1.5e2", f, 1, "x").ok(), Some(-150.0));
        for bad in ["nan", "inf", "-infinity", "1.2.3", ""] {
            let e = parse_f64(bad, f, 4, "x").err().map(|e| e.to_string()).unwrap_or_default();
            assert!(e.starts_with("x.txt:4: "), "{bad}: {e}");
        }
        assert_eq!(check_index(3, 3, f, 1, "vertex").ok(), Some(2));
        assert!(check_index(0, 3, f, 1, "vertex").is_err());
        assert!(check_index(4, 3, f, 1, "vertex").is_err());
        assert!(parse_count("-1", f, 1, "vertex").is_err());
        assert_eq!(fields(" 1, 2 ,3"), ["1", "2", "3"]);
        assert_eq!(fields("1\t2  3"), ["1", "2", "3"]);
        assert_eq!(fields("1,,3"), ["1", "", "3"]);
        assert_eq!(last_line("a\n\nb\n\n"), 3);
    }
}
