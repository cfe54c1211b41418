//! The ISO 10303-21 exchange structure (the clear-text encoding of a STEP file): the header
//! section, one or more data sections of entity instances `#N = NAME(...)` or complex
//! instances `#N = (A(...) B(...))`, parameters (integers, reals, strings with `''` and
//! `\X\`, `\X2\`, `\X4\`, `\S\` escapes, enumerations `.T.`, references, `$`, `*`, binaries,
//! lists and typed values `LENGTH_MEASURE(1.)`) and `/* comments */` anywhere between tokens.
//!
//! A byte-level recursive-descent reader: one pass, no token buffer, lines counted as it goes,
//! so every error names the line; nesting is bounded (64 levels), so no input can exhaust the
//! stack, and nothing is allocated beyond what the text holds.

use std::collections::HashMap;

/// A parameter value.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// `$`: not given.
    Null,
    /// `*`: derived (in a supertype's slot of a subtype).
    Derived,
    Int(i64),
    Real(f64),
    Str(String),
    /// `.NAME.` without the dots.
    Enum(String),
    /// `#N`.
    Ref(u64),
    /// `"..."`: a binary as its hexadecimal text.
    Binary(String),
    List(Vec<Value>),
    /// `NAME(params)`: a value of a defined type, such as `LENGTH_MEASURE(1.)`.
    Typed(String, Vec<Value>),
}

impl Value {
    /// What it is, for messages.
    pub fn kind(&self) -> &'static str {
        match self {
            Value::Null => "$",
            Value::Derived => "*",
            Value::Int(_) => "an integer",
            Value::Real(_) => "a real",
            Value::Str(_) => "a string",
            Value::Enum(_) => "an enumeration",
            Value::Ref(_) => "a reference",
            Value::Binary(_) => "a binary",
            Value::List(_) => "a list",
            Value::Typed(..) => "a typed value",
        }
    }
}

/// One entity record: its (upper-case) name and parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    pub name: String,
    pub args: Vec<Value>,
}

/// An entity instance: a simple one has one record, a complex one several (one per type in
/// the instance's supertype/subtype graph, in the file's order).
#[derive(Clone, Debug, PartialEq)]
pub struct Instance {
    pub id: u64,
    /// The line of its `#N`.
    pub line: usize,
    pub records: Vec<Record>,
    pub complex: bool,
}

impl Instance {
    /// The record of type `name` (the one record of a simple instance when it is `name`).
    pub fn part(&self, name: &str) -> Option<&Record> {
        self.records.iter().find(|r| r.name == name)
    }

    /// Its type for messages: `ADVANCED_FACE`, or `(A B C)` for a complex instance.
    pub fn type_name(&self) -> String {
        if self.complex {
            let names: Vec<&str> = self.records.iter().map(|r| r.name.as_str()).collect();
            format!("({})", names.join(" "))
        } else {
            self.records.first().map_or_else(String::new, |r| r.name.clone())
        }
    }

    /// Whether it is (or, complex, includes) type `name`.
    pub fn is(&self, name: &str) -> bool {
        self.records.iter().any(|r| r.name == name)
    }
}

/// A parsed exchange structure.
#[derive(Clone, Debug, Default)]
pub struct Exchange {
    /// The header section's records (FILE_DESCRIPTION, FILE_NAME, FILE_SCHEMA, ...).
    pub header: Vec<Record>,
    pub instances: Vec<Instance>,
    index: HashMap<u64, usize>,
}

impl Exchange {
    pub fn get(&self, id: u64) -> Option<&Instance> {
        self.index.get(&id).map(|&k| &self.instances[k])
    }

    /// The schema names of FILE_SCHEMA, upper case.
    pub fn schemas(&self) -> Vec<String> {
        let Some(r) = self.header.iter().find(|r| r.name == "FILE_SCHEMA") else { return Vec::new() };
        match r.args.first() {
            Some(Value::List(v)) => v
                .iter()
                .filter_map(|x| if let Value::Str(s) = x { Some(s.to_ascii_uppercase()) } else { None })
                .collect(),
            _ => Vec::new(),
        }
    }
}

/// A syntax error and its line.
#[derive(Clone, Debug, PartialEq)]
pub struct SyntaxError {
    pub line: usize,
    pub message: String,
}

type P<T> = Result<T, SyntaxError>;

const MAX_DEPTH: usize = 64;

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
    line: usize,
}

impl<'a> Reader<'a> {
    fn err<T>(&self, message: impl Into<String>) -> P<T> {
        Err(SyntaxError { line: self.line, message: message.into() })
    }

    /// Skips white space and comments.
    fn skip(&mut self) -> P<()> {
        loop {
            match self.b.get(self.at) {
                Some(b'\n') => {
                    self.line += 1;
                    self.at += 1;
                }
                Some(b' ' | b'\t' | b'\r' | 0x0c) => self.at += 1,
                Some(b'/') if self.b.get(self.at + 1) == Some(&b'*') => {
                    let start = self.line;
                    self.at += 2;
                    loop {
                        match self.b.get(self.at) {
                            None => {
                                return Err(SyntaxError {
                                    line: start,
                                    message: "a comment that is never closed (no */)".into(),
                                });
                            }
                            Some(b'*') if self.b.get(self.at + 1) == Some(&b'/') => {
                                self.at += 2;
                                break;
                            }
                            Some(b'\n') => {
                                self.line += 1;
                                self.at += 1;
                            }
                            _ => self.at += 1,
                        }
                    }
                }
                _ => return Ok(()),
            }
        }
    }

    fn peek(&mut self) -> P<Option<u8>> {
        self.skip()?;
        Ok(self.b.get(self.at).copied())
    }

    fn expect(&mut self, c: u8) -> P<()> {
        match self.peek()? {
            Some(x) if x == c => {
                self.at += 1;
                Ok(())
            }
            Some(x) => self.err(format!("expected '{}', found '{}'", c as char, printable(x))),
            None => self.err(format!("expected '{}', found the end of the file (truncated?)", c as char)),
        }
    }

    /// A keyword (`[A-Z_][A-Z0-9_]*`, or a user-defined `!NAME`), or a section word with a
    /// hyphen (`END-ISO-10303-21`).
    fn keyword(&mut self) -> P<String> {
        self.skip()?;
        let start = self.at;
        if self.b.get(self.at) == Some(&b'!') {
            self.at += 1;
        }
        while let Some(&c) = self.b.get(self.at) {
            if c.is_ascii_alphanumeric() || c == b'_' || c == b'-' {
                self.at += 1;
            } else {
                break;
            }
        }
        if self.at == start {
            return match self.b.get(self.at) {
                Some(&c) => self.err(format!("expected a keyword, found '{}'", printable(c))),
                None => self.err("expected a keyword, found the end of the file (truncated?)"),
            };
        }
        Ok(String::from_utf8_lossy(&self.b[start..self.at]).to_ascii_uppercase())
    }

    fn string(&mut self) -> P<String> {
        let start_line = self.line;
        self.at += 1; // the opening quote
        let mut out = String::new();
        loop {
            let Some(&c) = self.b.get(self.at) else {
                return Err(SyntaxError { line: start_line, message: "a string that is never closed".into() });
            };
            self.at += 1;
            match c {
                b'\'' => {
                    if self.b.get(self.at) == Some(&b'\'') {
                        out.push('\'');
                        self.at += 1;
                    } else {
                        return Ok(out);
                    }
                }
                // Line breaks are not part of a string (writers wrap long ones).
                b'\n' => self.line += 1,
                b'\r' => {}
                b'\\' => self.escape(&mut out)?,
                c if c < 0x80 => out.push(c as char),
                _ => {
                    // Not Part 21 (8-bit text), but common: take a UTF-8 sequence as it is.
                    let from = self.at - 1;
                    let mut end = self.at;
                    while end < self.b.len() && end - from < 4 && (self.b[end] & 0xc0) == 0x80 {
                        end += 1;
                    }
                    out.push_str(&String::from_utf8_lossy(&self.b[from..end]));
                    self.at = end;
                }
            }
        }
    }

    fn hex(&mut self, digits: usize) -> P<u32> {
        let Some(s) = self.b.get(self.at..self.at + digits) else { return self.err("a string escape cut short") };
        let s = std::str::from_utf8(s).ok().filter(|s| s.bytes().all(|c| c.is_ascii_hexdigit()));
        let Some(v) = s.and_then(|s| u32::from_str_radix(s, 16).ok()) else {
            return self.err("a string escape with a bad hexadecimal number");
        };
        self.at += digits;
        Ok(v)
    }

    /// After a backslash: `\\`, `\X\HH`, `\X2\HHHH...\X0\`, `\X4\HHHHHHHH...\X0\`, `\S\c`,
    /// `\P?\` (code page: ignored).
    fn escape(&mut self, out: &mut String) -> P<()> {
        let rest = &self.b[self.at..];
        if rest.first() == Some(&b'\\') {
            out.push('\\');
            self.at += 1;
        } else if rest.starts_with(b"X\\") {
            self.at += 2;
            let v = self.hex(2)?;
            out.push(char::from_u32(v).unwrap_or('\u{fffd}'));
        } else if rest.starts_with(b"X2\\") || rest.starts_with(b"X4\\") {
            let digits = if rest[1] == b'2' { 4 } else { 8 };
            self.at += 3;
            let mut units = Vec::new();
            while !self.b[self.at..].starts_with(b"\\X0\\") {
                if self.at >= self.b.len() {
                    return self.err("a \\X2\\ or \\X4\\ escape without its \\X0\\ end");
                }
                units.push(self.hex(digits)?);
            }
            self.at += 4;
            if digits == 4 {
                let u16s: Vec<u16> = units.iter().map(|&u| u as u16).collect();
                out.push_str(&String::from_utf16_lossy(&u16s));
            } else {
                out.extend(units.iter().map(|&u| char::from_u32(u).unwrap_or('\u{fffd}')));
            }
        } else if rest.starts_with(b"S\\") && rest.len() > 2 {
            out.push(char::from_u32(rest[2] as u32 + 0x80).unwrap_or('\u{fffd}'));
            self.at += 3;
        } else if rest.first() == Some(&b'P') && rest.get(2) == Some(&b'\\') {
            self.at += 3;
        } else {
            // A lone backslash: keep it.
            out.push('\\');
        }
        Ok(())
    }

    fn number(&mut self) -> P<Value> {
        let start = self.at;
        if matches!(self.b.get(self.at), Some(b'+' | b'-')) {
            self.at += 1;
        }
        let mut real = false;
        while let Some(&c) = self.b.get(self.at) {
            match c {
                b'0'..=b'9' => self.at += 1,
                b'.' => {
                    real = true;
                    self.at += 1;
                }
                b'E' | b'e' => {
                    real = true;
                    self.at += 1;
                    if matches!(self.b.get(self.at), Some(b'+' | b'-')) {
                        self.at += 1;
                    }
                }
                _ => break,
            }
        }
        let text = std::str::from_utf8(&self.b[start..self.at]).unwrap_or("");
        if !real && let Ok(v) = text.parse::<i64>() {
            return Ok(Value::Int(v));
        }
        // `1.` and `1.E3` are reals in Part 21; Rust parses both.
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Value::Real(v)),
            Ok(_) => self.err(format!("the number {text} is out of range")),
            Err(_) => self.err(format!("a bad number '{text}'")),
        }
    }

    fn id(&mut self) -> P<u64> {
        self.at += 1; // '#'
        let start = self.at;
        while self.b.get(self.at).is_some_and(u8::is_ascii_digit) {
            self.at += 1;
        }
        let text = std::str::from_utf8(&self.b[start..self.at]).unwrap_or("");
        match text.parse::<u64>() {
            Ok(v) => Ok(v),
            Err(_) => self.err(format!("a bad instance name '#{text}'")),
        }
    }

    /// A parenthesized parameter list.
    fn list(&mut self, depth: usize) -> P<Vec<Value>> {
        if depth > MAX_DEPTH {
            return self.err(format!("parameters nested deeper than {MAX_DEPTH}"));
        }
        self.expect(b'(')?;
        let mut out = Vec::new();
        if self.peek()? == Some(b')') {
            self.at += 1;
            return Ok(out);
        }
        loop {
            out.push(self.value(depth)?);
            match self.peek()? {
                Some(b',') => self.at += 1,
                Some(b')') => {
                    self.at += 1;
                    return Ok(out);
                }
                Some(c) => {
                    return self.err(format!("expected ',' or ')' in a parameter list, found '{}'", printable(c)));
                }
                None => return self.err("a parameter list cut short by the end of the file (truncated?)"),
            }
        }
    }

    fn value(&mut self, depth: usize) -> P<Value> {
        match self.peek()? {
            Some(b'$') => {
                self.at += 1;
                Ok(Value::Null)
            }
            Some(b'*') => {
                self.at += 1;
                Ok(Value::Derived)
            }
            Some(b'\'') => Ok(Value::Str(self.string()?)),
            Some(b'#') => Ok(Value::Ref(self.id()?)),
            Some(b'(') => Ok(Value::List(self.list(depth + 1)?)),
            Some(b'.') => {
                self.at += 1;
                let start = self.at;
                while self.b.get(self.at).is_some_and(|c| c.is_ascii_alphanumeric() || *c == b'_') {
                    self.at += 1;
                }
                let name = String::from_utf8_lossy(&self.b[start..self.at]).to_ascii_uppercase();
                if self.b.get(self.at) != Some(&b'.') || name.is_empty() {
                    return self.err("an enumeration without its closing '.'");
                }
                self.at += 1;
                Ok(Value::Enum(name))
            }
            Some(b'"') => {
                self.at += 1;
                let start = self.at;
                while self.b.get(self.at).is_some_and(u8::is_ascii_hexdigit) {
                    self.at += 1;
                }
                let text = String::from_utf8_lossy(&self.b[start..self.at]).into_owned();
                if self.b.get(self.at) != Some(&b'"') {
                    return self.err("a binary without its closing '\"'");
                }
                self.at += 1;
                Ok(Value::Binary(text))
            }
            Some(b'+' | b'-' | b'0'..=b'9') => self.number(),
            Some(c) if c.is_ascii_alphabetic() || c == b'_' || c == b'!' => {
                let name = self.keyword()?;
                let args = self.list(depth + 1)?;
                Ok(Value::Typed(name, args))
            }
            Some(c) => self.err(format!("expected a parameter, found '{}'", printable(c))),
            None => self.err("a parameter cut short by the end of the file (truncated?)"),
        }
    }

    /// `NAME(params)`.
    fn record(&mut self) -> P<Record> {
        let name = self.keyword()?;
        let args = self.list(0)?;
        Ok(Record { name, args })
    }

    fn instance(&mut self) -> P<Instance> {
        let line = self.line;
        let id = self.id()?;
        self.expect(b'=')?;
        let (records, complex) = if self.peek()? == Some(b'(') {
            self.at += 1;
            let mut records = Vec::new();
            while self.peek()? != Some(b')') {
                if self.peek()?.is_none() {
                    return self.err("a complex instance cut short by the end of the file (truncated?)");
                }
                records.push(self.record()?);
            }
            self.at += 1;
            if records.is_empty() {
                return self.err(format!("#{id} is an empty complex instance"));
            }
            (records, true)
        } else {
            (vec![self.record()?], false)
        };
        self.expect(b';')?;
        Ok(Instance { id, line, records, complex })
    }
}

fn printable(c: u8) -> String {
    if c.is_ascii_graphic() { (c as char).to_string() } else { format!("\\x{c:02x}") }
}

/// Parses a whole exchange structure.
pub fn parse(bytes: &[u8]) -> Result<Exchange, SyntaxError> {
    let mut r = Reader { b: bytes, at: 0, line: 1 };
    // A UTF-8 byte order mark.
    if bytes.starts_with(&[0xef, 0xbb, 0xbf]) {
        r.at = 3;
    }
    let magic = r.keyword()?;
    if magic != "ISO-10303-21" {
        return r.err(format!("not a STEP file: it starts with '{magic}', not 'ISO-10303-21;'"));
    }
    r.expect(b';')?;
    let mut x = Exchange::default();
    let mut seen_data = false;
    loop {
        let word = r.keyword()?;
        match word.as_str() {
            "HEADER" => {
                r.expect(b';')?;
                loop {
                    if r.peek()? == Some(b'E') && r.b[r.at..].starts_with(b"ENDSEC") {
                        r.keyword()?;
                        r.expect(b';')?;
                        break;
                    }
                    let rec = r.record()?;
                    r.expect(b';')?;
                    x.header.push(rec);
                }
            }
            "DATA" => {
                seen_data = true;
                if r.peek()? == Some(b'(') {
                    r.list(0)?;
                }
                r.expect(b';')?;
                loop {
                    match r.peek()? {
                        Some(b'#') => {
                            let inst = r.instance()?;
                            if let Some(&k) = x.index.get(&inst.id) {
                                let first = x.instances[k].line;
                                return Err(SyntaxError {
                                    line: inst.line,
                                    message: format!("#{} is defined twice (first on line {first})", inst.id),
                                });
                            }
                            x.index.insert(inst.id, x.instances.len());
                            x.instances.push(inst);
                        }
                        Some(_) => {
                            let w = r.keyword()?;
                            if w != "ENDSEC" {
                                return r.err(format!("expected an instance '#N = ...' or ENDSEC, found '{w}'"));
                            }
                            r.expect(b';')?;
                            break;
                        }
                        None => return r.err("the data section is cut short by the end of the file (truncated?)"),
                    }
                }
            }
            "END-ISO-10303-21" => {
                r.expect(b';')?;
                break;
            }
            // Sections of edition 3 that carry no geometry: skipped to their ENDSEC.
            "ANCHOR" | "REFERENCE" | "SIGNATURE" => loop {
                match r.b.get(r.at) {
                    None => return r.err(format!("the {word} section is cut short by the end of the file")),
                    Some(b'\n') => r.line += 1,
                    Some(b'E') if r.b[r.at..].starts_with(b"ENDSEC;") => {
                        r.at += 7;
                        break;
                    }
                    _ => {}
                }
                r.at += 1;
            },
            w => return r.err(format!("expected HEADER, DATA or END-ISO-10303-21, found '{w}'")),
        }
    }
    if !seen_data {
        return r.err("the file has no DATA section");
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "ISO-10303-21;\nHEADER;\n/* a comment */\nFILE_DESCRIPTION(('x'),'2;1');\n\
        FILE_SCHEMA(('AUTOMOTIVE_DESIGN { 1 0 10303 214 1 1 1 1 }'));\nENDSEC;\nDATA;\n\
        #1=CARTESIAN_POINT('it''s \\X\\E9 \\X2\\00F800E9\\X0\\',(0.,1.5E1,-2));\n\
        #2 = ( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.) );\n\
        #3=UNCERTAINTY_MEASURE_WITH_UNIT(LENGTH_MEASURE(1.E-07),#2,'d',$);\nENDSEC;\nEND-ISO-10303-21;\n";

    #[test]
    fn reads_instances_escapes_and_complex_forms() {
        let x = parse(SMALL.as_bytes()).expect("parses");
        assert_eq!(x.instances.len(), 3);
        assert_eq!(x.schemas(), vec!["AUTOMOTIVE_DESIGN { 1 0 10303 214 1 1 1 1 }".to_string()]);
        let p = x.get(1).expect("#1");
        assert_eq!(p.line, 8);
        assert_eq!(p.records[0].args[0], Value::Str("it's \u{e9} \u{f8}\u{e9}".into()));
        assert_eq!(p.records[0].args[1], Value::List(vec![Value::Real(0.0), Value::Real(15.0), Value::Int(-2)]));
        let u = x.get(2).expect("#2");
        assert!(u.complex && u.is("SI_UNIT") && u.is("LENGTH_UNIT"));
        assert_eq!(
            u.part("SI_UNIT").map(|r| r.args.clone()),
            Some(vec![Value::Enum("MILLI".into()), Value::Enum("METRE".into())])
        );
        assert_eq!(u.part("NAMED_UNIT").map(|r| r.args.clone()), Some(vec![Value::Derived]));
        let m = x.get(3).expect("#3");
        assert_eq!(m.records[0].args[0], Value::Typed("LENGTH_MEASURE".into(), vec![Value::Real(1e-7)]));
        assert_eq!(m.records[0].args[3], Value::Null);
        assert_eq!(u.type_name(), "(LENGTH_UNIT NAMED_UNIT SI_UNIT)");
    }

    #[test]
    fn errors_name_the_line() {
        // Truncated anywhere: an error, never a panic.
        for cut in 0..SMALL.trim_end().len() {
            if let Err(e) = parse(&SMALL.as_bytes()[..cut]) {
                assert!(e.line >= 1 && e.line <= 12, "{cut}: {e:?}");
            } else {
                panic!("a file cut at {cut} parsed");
            }
        }
        let dup = SMALL.replace("#3=", "#1=");
        let e = parse(dup.as_bytes()).expect_err("duplicate");
        assert_eq!(e.line, 10);
        assert!(e.message.contains("#1 is defined twice (first on line 8)"), "{}", e.message);
        let bad = SMALL.replace("(0.,1.5E1,-2)", "(0.,1.5E1 -2)");
        let e = parse(bad.as_bytes()).expect_err("bad list");
        assert_eq!(e.line, 8, "{e:?}");
        let deep =
            format!("ISO-10303-21;\nDATA;\n#1=A({}1{});\nENDSEC;\nEND-ISO-10303-21;", "(".repeat(100), ")".repeat(100));
        assert!(parse(deep.as_bytes()).expect_err("deep").message.contains("nested deeper"));
        assert!(parse(b"ISO-10303-21;\nHEADER;\nENDSEC;\nEND-ISO-10303-21;").is_err());
    }
}
