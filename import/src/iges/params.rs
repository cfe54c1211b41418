//! Free-format parameter data: fields separated by the parameter delimiter, a record ended by
//! the record delimiter (both from the global section, `,` and `;` by default), Hollerith
//! strings `nH...` that may contain either delimiter, and reals with `E` or `D` exponents.

use std::fmt;

/// An error inside one entity (or the global section), at a 1-based line of the file.
#[derive(Clone, Debug, PartialEq)]
pub struct EntityError {
    pub line: usize,
    pub message: String,
    /// The entity (type, directory line) the message is about, where it is not the one being
    /// read when the error surfaces: [`EntityError::text`] names it.
    pub entity: Option<(i32, usize)>,
}

impl EntityError {
    pub fn new(line: usize, message: impl Into<String>) -> Self {
        Self { line, message: message.into(), entity: None }
    }

    /// An error about entity `etype` at directory line `de`.
    pub fn about(etype: i32, de: usize, line: usize, message: impl Into<String>) -> Self {
        Self { line, message: message.into(), entity: Some((etype, de)) }
    }

    /// The message, naming its entity unless that is `reading` (the entity whose report
    /// shows it, and names it already).
    pub fn text_within(&self, reading: Option<(i32, usize)>) -> String {
        match self.entity {
            Some((t, de)) if self.entity != reading => format!("{t} at D {de}: {}", self.message),
            _ => self.message.clone(),
        }
    }

    /// The message, naming its entity.
    pub fn text(&self) -> String {
        self.text_within(None)
    }
}

impl fmt::Display for EntityError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.line, self.text())
    }
}

pub type R<T> = Result<T, EntityError>;

/// One field: its text (Hollerith strings without the `nH` prefix) and its file line.
#[derive(Clone, Debug, PartialEq)]
pub struct Token {
    pub text: String,
    pub hollerith: bool,
    pub line: usize,
}

fn latin1(bytes: &[u8]) -> String {
    bytes.iter().map(|&b| b as char).collect()
}

/// Splits `data` into fields up to the record delimiter. `line_of(offset)` gives the file line
/// of a byte offset (the data is several records' columns concatenated).
pub fn tokenize(data: &[u8], pd: u8, rd: u8, line_of: &dyn Fn(usize) -> usize) -> R<Vec<Token>> {
    let n = data.len();
    let mut i = 0;
    let mut out = Vec::new();
    loop {
        while i < n && data[i] == b' ' {
            i += 1;
        }
        let mut j = i;
        while j < n && data[j].is_ascii_digit() {
            j += 1;
        }
        let token;
        if j > i && j < n && (data[j] == b'H' || data[j] == b'h') {
            let count: usize = latin1(&data[i..j])
                .parse()
                .map_err(|_| EntityError::new(line_of(i), "Hollerith count is too large"))?;
            let (s, mut e) = (j + 1, j + 1 + count);
            // Some writers count wrong (Rhino 2022: `38H` before 32 characters and a comma):
            // when the string does not end at a delimiter but holds one followed by blanks
            // only, it ends there.
            let ends =
                |e: usize| e >= n || matches!(data[e..].iter().find(|b| **b != b' '), Some(&c) if c == pd || c == rd);
            if !ends(e.min(n)) {
                let stop = e.min(n);
                if let Some(q) = (s..stop)
                    .rev()
                    .find(|&q| (data[q] == pd || data[q] == rd) && data[q + 1..stop].iter().all(|b| *b == b' '))
                {
                    e = q;
                }
            }
            if e > n {
                let msg = format!("Hollerith string of {count} characters runs past the end of the data");
                return Err(EntityError::new(line_of(i), msg));
            }
            token = Token { text: latin1(&data[s..e]), hollerith: true, line: line_of(i) };
            i = e;
            while i < n && data[i] == b' ' {
                i += 1;
            }
            if i < n && data[i] != pd && data[i] != rd {
                let msg = format!("expected a delimiter after the Hollerith string `{}`", token.text);
                return Err(EntityError::new(line_of(i), msg));
            }
        } else {
            while j < n && data[j] != pd && data[j] != rd {
                j += 1;
            }
            token = Token {
                text: latin1(&data[i..j]).trim().to_string(),
                hollerith: false,
                line: line_of(i.min(n.max(1) - 1)),
            };
            i = j;
        }
        out.push(token);
        if i >= n {
            let line = line_of(n.max(1) - 1);
            let msg = format!("the parameter data ends without the record delimiter `{}`", rd as char);
            return Err(EntityError::new(line, msg));
        }
        let d = data[i];
        i += 1;
        if d == rd {
            return Ok(out);
        }
    }
}

/// Parses an IGES real: `1.`, `.5`, `-2.5E-3`, `1.0D0`; blanks are ignored.
pub fn parse_real(text: &str) -> Option<f64> {
    let t: String = text.chars().filter(|c| *c != ' ').map(|c| if c == 'D' || c == 'd' { 'E' } else { c }).collect();
    if t.is_empty() {
        return Some(0.0);
    }
    let v: f64 = t.parse().ok()?;
    v.is_finite().then_some(v)
}

/// Parses an IGES integer (an integral real such as `3.` is accepted too).
pub fn parse_int(text: &str) -> Option<i64> {
    let t = text.trim();
    if t.is_empty() {
        return Some(0);
    }
    if let Ok(v) = t.parse::<i64>() {
        return Some(v);
    }
    let v = parse_real(t)?;
    (v.fract() == 0.0 && v.abs() < 1e15).then_some(v as i64)
}

/// The parameters of one entity; `tokens[0]` is the entity type.
#[derive(Clone, Debug)]
pub struct Params {
    pub tokens: Vec<Token>,
    pub etype: i32,
    /// The entity's first D line (its directory pointer).
    pub de: usize,
    /// File line of the last record, for errors about missing fields.
    pub last_line: usize,
}

impl Params {
    pub fn len(&self) -> usize {
        self.tokens.len()
    }

    pub fn is_empty(&self) -> bool {
        self.tokens.is_empty()
    }

    fn tok(&self, i: usize) -> R<&Token> {
        self.tokens.get(i).ok_or_else(|| {
            let msg = format!(
                "entity {} (D {}): parameter {i} is missing (the record has {})",
                self.etype,
                self.de,
                self.tokens.len().saturating_sub(1)
            );
            EntityError::new(self.last_line, msg)
        })
    }

    /// Parameter `i` as a real; an empty field is 0.
    pub fn real(&self, i: usize) -> R<f64> {
        let t = self.tok(i)?;
        parse_real(&t.text).filter(|_| !t.hollerith).ok_or_else(|| {
            let msg = format!("entity {} (D {}): parameter {i} `{}` is not a number", self.etype, self.de, t.text);
            EntityError::new(t.line, msg)
        })
    }

    /// Parameter `i` as a real, or `default` when the record ends before it.
    pub fn real_or(&self, i: usize, default: f64) -> R<f64> {
        if i >= self.tokens.len() { Ok(default) } else { self.real(i) }
    }

    /// Parameter `i` as an integer (or pointer); an empty field is 0.
    pub fn int(&self, i: usize) -> R<i64> {
        let t = self.tok(i)?;
        parse_int(&t.text).filter(|_| !t.hollerith).ok_or_else(|| {
            let msg = format!("entity {} (D {}): parameter {i} `{}` is not an integer", self.etype, self.de, t.text);
            EntityError::new(t.line, msg)
        })
    }

    /// Parameter `i` as a count in `0..=max`.
    pub fn count(&self, i: usize, max: i64) -> R<usize> {
        let v = self.int(i)?;
        if !(0..=max).contains(&v) {
            let msg = format!("entity {} (D {}): parameter {i} is {v}, outside 0..={max}", self.etype, self.de);
            return Err(EntityError::new(self.tok(i)?.line, msg));
        }
        Ok(v as usize)
    }

    pub fn line(&self, i: usize) -> usize {
        self.tokens.get(i).map_or(self.last_line, |t| t.line)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toks(s: &str) -> R<Vec<String>> {
        Ok(tokenize(s.as_bytes(), b',', b';', &|o| 10 + o / 10)?.into_iter().map(|t| t.text).collect())
    }

    #[test]
    fn fields_hollerith_and_defaults() {
        assert_eq!(toks("128,1, 2.5D0,,4Ha,;b,7;junk").expect("ok"), ["128", "1", "2.5D0", "", "a,;b", "7"]);
        assert_eq!(toks("3H;;;;").expect("ok"), [";;;"]);
        // A wrong count (as Rhino writes file names): the string ends at its delimiter.
        assert_eq!(toks("6Hab,   12,3;").expect("ok"), ["ab", "12", "3"]);
        let e = toks("1,2,3").expect_err("error");
        assert!(e.message.contains("without the record delimiter"), "{e}");
        let e = toks("1,9Habc;").expect_err("error");
        assert!(e.message.contains("runs past the end"), "{e}");
        assert_eq!(e.line, 10);
    }

    #[test]
    fn numbers() {
        assert_eq!(parse_real("1.0D0"), Some(1.0));
        assert_eq!(parse_real(" -2.5E-3 "), Some(-2.5e-3));
        assert_eq!(parse_real("1."), Some(1.0));
        assert_eq!(parse_real(".5d1"), Some(5.0));
        assert_eq!(parse_real("1.2.3"), None);
        assert_eq!(parse_real("inf"), None);
        assert_eq!(parse_int("42"), Some(42));
        assert_eq!(parse_int("3."), Some(3));
        assert_eq!(parse_int("3.5"), None);
    }
}
