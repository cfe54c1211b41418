//! The parsed file: global section (delimiters, units), directory entries (type, parameter
//! pointer, transform pointer, status, colour, form, label) and access to each entity's
//! parameters, its composed 124 transform and its colour.

use std::path::{Path, PathBuf};

use glam::{DAffine3, DMat3, DVec3};

use super::params::{EntityError, Params, R, Token, parse_int, parse_real, tokenize};
use super::sections::{Record, Sections, split_sections};
use crate::ImportError;

/// The global section fields the importer uses.
#[derive(Clone, Debug)]
pub struct Global {
    pub param_delim: u8,
    pub record_delim: u8,
    /// All fields from field 3 on (`fields[0]` is field 3, the sender's product id).
    pub fields: Vec<Token>,
    /// Field 13, model space scale.
    pub scale: f64,
    /// Field 14 unit flag and field 15 unit name (`MM`, `IN`, ...).
    pub unit_flag: i64,
    pub units: String,
    /// Field 5, the native system that wrote the file.
    pub system: String,
}

impl Global {
    fn field(&self, n: usize) -> Option<&Token> {
        self.fields.get(n.checked_sub(3)?)
    }
}

/// Directory entry status: blank (0 visible, 1 blanked), subordinate (0 independent,
/// 1 physically dependent, 2 logically dependent, 3 both), entity use, hierarchy.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Status {
    pub blank: u8,
    pub subordinate: u8,
    pub entity_use: u8,
    pub hierarchy: u8,
}

#[derive(Clone, Debug)]
pub struct Entry {
    /// The sequence number of the entry's first D record (the pointer other entities use).
    pub de: usize,
    /// Its 1-based line in the file.
    pub line: usize,
    pub etype: i32,
    pub pdata: i64,
    pub level: i64,
    pub transform: i64,
    pub status: Status,
    pub colour: i64,
    pub pcount: i64,
    pub form: i64,
    pub label: String,
}

#[derive(Clone, Debug)]
pub struct Model {
    pub file: PathBuf,
    pub global: Global,
    pub entries: Vec<Entry>,
    parameter: Vec<Record>,
    pub notes: Vec<(usize, String)>,
}

fn field(rec: &Record, k: usize) -> &[u8] {
    &rec.data[8 * k..8 * k + 8]
}

fn int_field(rec: &Record, k: usize, file: &Path) -> Result<i64, ImportError> {
    let text = String::from_utf8_lossy(field(rec, k));
    parse_int(&text).ok_or_else(|| {
        let msg = format!("directory field {} `{}` is not an integer", k + 1, text.trim());
        ImportError::at(file, rec.line, msg)
    })
}

fn status(rec: &Record, file: &Path) -> Result<Status, ImportError> {
    let text = String::from_utf8_lossy(field(rec, 8)).trim().replace(' ', "0");
    let bad = || ImportError::at(file, rec.line, format!("directory status `{text}` is not 8 digits"));
    if text.len() > 8 || !text.bytes().all(|b| b.is_ascii_digit()) {
        return Err(bad());
    }
    let t = format!("{text:0>8}");
    let pair = |k: usize| t[2 * k..2 * k + 2].parse::<u8>().map_err(|_| bad());
    Ok(Status { blank: pair(0)?, subordinate: pair(1)?, entity_use: pair(2)?, hierarchy: pair(3)? })
}

fn parse_global(records: &[Record], file: &Path) -> Result<Global, ImportError> {
    let data: Vec<u8> = records.iter().flat_map(|r| r.data.iter().copied()).collect();
    let line_of = |o: usize| records.get(o / 72).map_or(records.last().map_or(1, |r| r.line), |r| r.line);
    let err = |o: usize, m: &str| ImportError::at(file, line_of(o), m.to_string());
    if data.iter().all(|b| *b == b' ') {
        return Err(ImportError::in_file(file, "the global (G) section is missing or empty"));
    }
    // Fields 1 and 2 are the delimiters themselves, `1H,` and `1H;`, or empty for the defaults.
    let mut i = data.iter().position(|b| *b != b' ').unwrap_or(0);
    let delim = |i: &mut usize, default: u8| -> Result<u8, ImportError> {
        if data.get(*i..*i + 2).is_some_and(|s| s.eq_ignore_ascii_case(b"1H")) {
            let c = *data.get(*i + 2).ok_or_else(|| err(*i, "the global section ends inside a delimiter"))?;
            *i += 3;
            Ok(c)
        } else {
            Ok(default)
        }
    };
    let pd = delim(&mut i, b',')?;
    if data.get(i) != Some(&pd) {
        return Err(err(i, "the global section must start with its parameter delimiter (`1H,` or `,`)"));
    }
    i += 1;
    let rd = delim(&mut i, b';')?;
    let fields = match data.get(i) {
        Some(&c) if c == rd => Vec::new(),
        Some(&c) if c == pd => {
            let rest = &data[i + 1..];
            tokenize(rest, pd, rd, &|o| line_of(o + i + 1)).map_err(|e| ImportError::at(file, e.line, e.text()))?
        }
        _ => return Err(err(i, "expected a delimiter after the record delimiter field")),
    };
    let mut g = Global {
        param_delim: pd,
        record_delim: rd,
        fields,
        scale: 1.0,
        unit_flag: 2,
        units: "MM".into(),
        system: String::new(),
    };
    if let Some(t) = g.field(13) {
        g.scale = parse_real(&t.text).filter(|s| *s > 0.0).unwrap_or(1.0);
    }
    if let Some(t) = g.field(14) {
        g.unit_flag = parse_int(&t.text).unwrap_or(2);
    }
    if let Some(t) = g.field(15).filter(|t| !t.text.trim().is_empty()) {
        g.units = t.text.trim().to_string();
    }
    if let Some(t) = g.field(5) {
        g.system = t.text.trim().to_string();
    }
    Ok(g)
}

impl Model {
    pub fn parse(bytes: &[u8], file: &Path) -> Result<Self, ImportError> {
        let Sections { global, directory, parameter, notes, .. } = split_sections(bytes, file)?;
        let global = parse_global(&global, file)?;
        let mut entries = Vec::with_capacity(directory.len() / 2);
        for (k, pair) in directory.chunks_exact(2).enumerate() {
            let (a, b) = (&pair[0], &pair[1]);
            let etype = int_field(a, 0, file)?;
            if int_field(b, 0, file)? != etype {
                let msg =
                    format!("the entry's second record says entity type {}, the first {etype}", int_field(b, 0, file)?);
                return Err(ImportError::at(file, b.line, msg));
            }
            entries.push(Entry {
                de: 2 * k + 1,
                line: a.line,
                etype: etype as i32,
                pdata: int_field(a, 1, file)?,
                level: int_field(a, 4, file)?,
                transform: int_field(a, 6, file)?,
                status: status(a, file)?,
                colour: int_field(b, 2, file)?,
                pcount: int_field(b, 3, file)?,
                form: int_field(b, 4, file)?,
                label: String::from_utf8_lossy(field(b, 7)).trim().to_string(),
            });
        }
        Ok(Self { file: file.to_path_buf(), global, entries, parameter, notes })
    }

    /// The entry a directory pointer names (odd, 1-based D sequence number).
    pub fn entry(&self, de: i64, from_line: usize) -> R<&Entry> {
        let k = (de - 1) / 2;
        if de <= 0 || de % 2 == 0 || k as usize >= self.entries.len() {
            let msg =
                format!("directory pointer {de} is out of range (the D section has {} entries)", self.entries.len());
            return Err(EntityError::new(from_line, msg));
        }
        Ok(&self.entries[k as usize])
    }

    /// The entity's parameter record, tokenized (columns 1-64 of its P lines).
    pub fn params(&self, e: &Entry) -> R<Params> {
        let n = self.parameter.len() as i64;
        if e.pdata < 1 || e.pcount < 1 || e.pdata + e.pcount - 1 > n {
            let msg = format!(
                "entity {} (D {}): parameter pointer {} with {} lines is out of range (the P section has {n} lines)",
                e.etype, e.de, e.pdata, e.pcount
            );
            return Err(EntityError::new(e.line, msg));
        }
        let recs = &self.parameter[(e.pdata - 1) as usize..(e.pdata - 1 + e.pcount) as usize];
        let data: Vec<u8> = recs.iter().flat_map(|r| r.data[..64].iter().copied()).collect();
        let line_of = |o: usize| recs[(o / 64).min(recs.len() - 1)].line;
        let (pd, rd) = (self.global.param_delim, self.global.record_delim);
        let tokens = tokenize(&data, pd, rd, &line_of)?;
        let last_line = recs[recs.len() - 1].line;
        let p = Params { tokens, etype: e.etype, de: e.de, last_line };
        let first = p.int(0)?;
        if first != e.etype as i64 {
            let msg = format!("the parameter record of D {} starts with entity type {first}, not {}", e.de, e.etype);
            return Err(EntityError::new(recs[0].line, msg));
        }
        Ok(p)
    }

    /// The entity's transform: its 124 matrix, composed along the 124s' own pointers.
    pub fn transform(&self, e: &Entry) -> R<DAffine3> {
        let mut m = DAffine3::IDENTITY;
        let mut ptr = e.transform;
        let mut line = e.line;
        for _ in 0..64 {
            if ptr == 0 {
                return Ok(m);
            }
            let t = self.entry(ptr, line)?;
            if t.etype != 124 {
                return Err(EntityError::new(
                    line,
                    format!("transform pointer {ptr} names entity type {}, not 124", t.etype),
                ));
            }
            let p = self.params(t)?;
            let r = |i: usize| p.real(i);
            let mat = DMat3::from_cols_array(&[r(1)?, r(5)?, r(9)?, r(2)?, r(6)?, r(10)?, r(3)?, r(7)?, r(11)?]);
            let tr = DVec3::new(r(4)?, r(8)?, r(12)?);
            let t124 = DAffine3::from_mat3_translation(mat, tr);
            check_placement(&t124, t.line)
                .map_err(|e| EntityError::new(e.line, format!("124 at D {ptr}: {}", e.text())))?;
            m = t124 * m;
            check_placement(&m, t.line)
                .map_err(|e| EntityError::new(e.line, format!("the 124 chain up to D {ptr}: {}", e.text())))?;
            line = t.line;
            ptr = t.transform;
        }
        Err(EntityError::new(e.line, "the chain of 124 transforms is cyclic or longer than 64"))
    }

    /// The entity's colour: the 8 standard colours, or a pointer to a 314 (RGB in percent).
    pub fn colour(&self, e: &Entry) -> R<Option<DVec3>> {
        const STANDARD: [[f64; 3]; 8] = [
            [0.05, 0.05, 0.05],
            [0.8, 0.1, 0.1],
            [0.1, 0.7, 0.1],
            [0.1, 0.2, 0.8],
            [0.85, 0.8, 0.1],
            [0.8, 0.1, 0.8],
            [0.1, 0.75, 0.8],
            [0.85, 0.85, 0.85],
        ];
        match e.colour {
            0 => Ok(None),
            c @ 1..=8 => Ok(Some(DVec3::from_array(STANDARD[c as usize - 1]))),
            c if c < 0 => {
                let d = self.entry(-c, e.line)?;
                if d.etype != 314 {
                    return Ok(None);
                }
                let p = self.params(d)?;
                let rgb = DVec3::new(p.real(1)?, p.real(2)?, p.real(3)?) / 100.0;
                Ok(Some(rgb.clamp(DVec3::ZERO, DVec3::ONE)))
            }
            _ => Ok(None),
        }
    }
}

/// Placements (124 transforms, 408 instances) beyond these scale factors or translations, and
/// control points beyond this coordinate, are refused: they are not a CAD model's, and they
/// would make the model's size, and the tolerance that follows it, meaningless.
pub const MAX_SCALE: f64 = 1e12;
pub const MAX_COORDINATE: f64 = 1e15;

/// Whether `m` is a usable placement: finite, not singular, its scale within
/// `1 / MAX_SCALE ..= MAX_SCALE` and its translation at most `MAX_COORDINATE`.
pub fn check_placement(m: &DAffine3, line: usize) -> R<()> {
    let a = m.matrix3;
    let norm = a.to_cols_array().iter().fold(0.0f64, |s, x| s.max(x.abs()));
    let t = m.translation;
    if !(norm.is_finite() && t.is_finite()) {
        return Err(EntityError::new(line, "the transform is not finite"));
    }
    if norm == 0.0 {
        return Err(EntityError::new(line, "the transform is singular (all zero)"));
    }
    if !(1.0 / MAX_SCALE..=MAX_SCALE).contains(&norm) {
        return Err(EntityError::new(
            line,
            format!("the transform scales by {norm:e}: at most {MAX_SCALE:e} either way"),
        ));
    }
    let det = a.determinant();
    if !(det.abs() > 1e-9 * norm.powi(3)) {
        return Err(EntityError::new(line, format!("the transform is singular (determinant {det:e})")));
    }
    if !(t.abs().max_element() <= MAX_COORDINATE) {
        return Err(EntityError::new(
            line,
            format!("the transform moves by {:e}: at most {MAX_COORDINATE:e}", t.abs().max_element()),
        ));
    }
    Ok(())
}
