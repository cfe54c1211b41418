//! The compressed BTF file (`.btf`), the renderer's own cache format, little-endian:
//!
//! ```text
//! 0   8 bytes  magic "FFBTF\x1a\n\0"
//! 8   u32      version (2; version 1 stored f32 bases: re-make such files)
//! 12  u32      directions per hemisphere (81, the UBO2003 table)
//! 16  u32 x 5  width, height, clusters, components, source (0 unknown, else micro-geometry code)
//! 36  f64 x 3  compression RMS error, max error, RMS of the raw values
//! 60  u16      cluster per texel (width x height)
//!     f32      weights per texel (components + 1, times their rows' steps)
//!     i16      per cluster, per pair (i * 81 + o), components + 1 RGB rows (mean first),
//!              each row in its own step, which the weights carry
//!     u64      FNV-1a hash of every byte before it
//! ```

use std::path::{Path, PathBuf};

use super::compressed::{Btf, CompressionStats, MAX_COMPONENTS};
use super::directions::{DIRECTIONS, PAIRS};
use super::microgeometry::MaterialKind;

pub const MAGIC: [u8; 8] = *b"FFBTF\x1a\n\0";
pub const VERSION: u32 = 2;
const HEADER: usize = 60;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum FormatError {
    #[error("not a Freeform BTF file (bad magic bytes)")]
    BadMagic,
    #[error(
        "BTF file version {0}; this program reads version {VERSION} (make the file again with `freeform btf make`)"
    )]
    Version(u32),
    #[error("truncated: {what} needs {needed} bytes at offset {at}, the file has {len}")]
    Truncated { what: &'static str, needed: usize, at: usize, len: usize },
    #[error("{0}")]
    Invalid(String),
    #[error("checksum mismatch: the file is damaged")]
    Checksum,
    #[error("{0} bytes after the end of the data")]
    Trailing(usize),
}

#[derive(Debug, thiserror::Error)]
#[error("{}: {kind}", path.display())]
pub struct BtfFileError {
    pub path: PathBuf,
    pub kind: FileErrorKind,
}

#[derive(Debug, thiserror::Error)]
pub enum FileErrorKind {
    #[error("{0}")]
    Io(#[from] std::io::Error),
    #[error("{0}")]
    Format(#[from] FormatError),
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3))
}

pub fn encode(b: &Btf) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER + b.bytes() + 8);
    out.extend_from_slice(&MAGIC);
    let source = b.source.map_or(0, MaterialKind::code);
    for v in
        [VERSION, DIRECTIONS as u32, b.width as u32, b.height as u32, b.clusters as u32, b.components as u32, source]
    {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for v in [b.stats.rms_error, b.stats.max_error, b.stats.rms_value] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    b.texel_cluster.iter().for_each(|c| out.extend_from_slice(&c.to_le_bytes()));
    b.texel_weights.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes()));
    b.basis_values().iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes()));
    let h = fnv1a(&out);
    out.extend_from_slice(&h.to_le_bytes());
    out
}

struct Reader<'a> {
    buf: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &'static str) -> Result<&'a [u8], FormatError> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.buf.len());
        let Some(end) = end else {
            return Err(FormatError::Truncated { what, needed: n, at: self.at, len: self.buf.len() });
        };
        let s = &self.buf[self.at..end];
        self.at = end;
        Ok(s)
    }

    fn u32(&mut self, what: &'static str) -> Result<u32, FormatError> {
        let s = self.take(4, what)?;
        Ok(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
    }

    fn f64(&mut self, what: &'static str) -> Result<f64, FormatError> {
        let s = self.take(8, what)?;
        Ok(f64::from_le_bytes(std::array::from_fn(|k| s[k])))
    }

    fn f32s(&mut self, n: usize, what: &'static str) -> Result<Vec<f32>, FormatError> {
        let bytes = n.checked_mul(4).ok_or_else(|| FormatError::Invalid(format!("{what}: size overflows")))?;
        let s = self.take(bytes, what)?;
        let v: Vec<f32> = s.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
        if let Some(k) = v.iter().position(|x| !x.is_finite()) {
            return Err(FormatError::Invalid(format!("{what}: value {k} is not finite")));
        }
        Ok(v)
    }
}

pub fn decode(buf: &[u8]) -> Result<Btf, FormatError> {
    let mut r = Reader { buf, at: 0 };
    if r.take(8, "the magic bytes")? != MAGIC {
        return Err(FormatError::BadMagic);
    }
    let version = r.u32("the version")?;
    if version != VERSION {
        return Err(FormatError::Version(version));
    }
    let dirs = r.u32("the header")?;
    if dirs as usize != DIRECTIONS {
        return Err(FormatError::Invalid(format!("{dirs} directions; only the 81-direction UBO2003 table is known")));
    }
    let (width, height) = (r.u32("the header")? as usize, r.u32("the header")? as usize);
    let (clusters, components) = (r.u32("the header")? as usize, r.u32("the header")? as usize);
    let source = r.u32("the header")?;
    if !(1..=8192).contains(&width) || !(1..=8192).contains(&height) {
        return Err(FormatError::Invalid(format!("texture size {width} x {height} (1 to 8192 each)")));
    }
    if !(1..=65_535).contains(&clusters) || components > MAX_COMPONENTS {
        return Err(FormatError::Invalid(format!(
            "{clusters} clusters, {components} components (1 to 65535 clusters, at most {MAX_COMPONENTS} components)"
        )));
    }
    let source = match source {
        0 => None,
        c => Some(
            MaterialKind::from_code(c).ok_or_else(|| FormatError::Invalid(format!("unknown source material {c}")))?,
        ),
    };
    let stats = CompressionStats {
        rms_error: r.f64("the header")?,
        max_error: r.f64("the header")?,
        rms_value: r.f64("the header")?,
    };
    let texels = width * height;
    let stride = components + 1;
    // The whole size first, so a truncated or lying header fails before allocating.
    let body = texels * 2 + texels * stride * 4 + clusters * PAIRS * stride * 3 * 2 + 8;
    if buf.len() < HEADER + body {
        return Err(FormatError::Truncated { what: "the data", needed: body, at: HEADER, len: buf.len() });
    }
    let c = r.take(texels * 2, "the texel clusters")?;
    let texel_cluster: Vec<u16> = c.chunks_exact(2).map(|c| u16::from_le_bytes([c[0], c[1]])).collect();
    if let Some(t) = texel_cluster.iter().position(|&c| c as usize >= clusters) {
        return Err(FormatError::Invalid(format!("texel {t} names cluster {}, of {clusters}", texel_cluster[t])));
    }
    let texel_weights = r.f32s(texels * stride, "the texel weights")?;
    let q = r.take(clusters * PAIRS * stride * 3 * 2, "the cluster bases")?;
    let values: Vec<i16> = q.chunks_exact(2).map(|c| i16::from_le_bytes([c[0], c[1]])).collect();
    let end = r.at;
    let s = r.take(8, "the checksum")?;
    if u64::from_le_bytes(std::array::from_fn(|k| s[k])) != fnv1a(&buf[..end]) {
        return Err(FormatError::Checksum);
    }
    if r.at != buf.len() {
        return Err(FormatError::Trailing(buf.len() - r.at));
    }
    Ok(Btf::from_stored((width, height), (clusters, components), texel_cluster, texel_weights, &values, source, stats))
}

pub fn read(path: &Path) -> Result<Btf, BtfFileError> {
    let err = |kind: FileErrorKind| BtfFileError { path: path.to_owned(), kind };
    let bytes = std::fs::read(path).map_err(|e| err(e.into()))?;
    decode(&bytes).map_err(|e| err(e.into()))
}

/// Writes `b` to `path` atomically (a temporary file beside it, then renamed), so that a
/// reader never sees half a file.
pub fn write(path: &Path, b: &Btf) -> Result<(), BtfFileError> {
    let err = |e: std::io::Error| BtfFileError { path: path.to_owned(), kind: e.into() };
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".{}.tmp", std::process::id()));
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, encode(b)).map_err(err)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        err(e)
    })
}

#[cfg(test)]
mod tests {
    use super::super::compress::{CompressSettings, compress};
    use super::super::measure::RawBtf;
    use super::super::microgeometry::MicroGeometry;
    use super::*;

    fn small() -> Btf {
        let raw = RawBtf::measure(&MicroGeometry::new(MaterialKind::Plastic, 2, 2));
        compress(
            &raw,
            &CompressSettings { clusters: 2, components: 2, iterations: 4, reassign: 1 },
            Some(MaterialKind::Plastic),
        )
    }

    #[test]
    fn btf_file_round_trips_and_every_damage_is_an_error() {
        let b = small();
        let bytes = encode(&b);
        assert_eq!(decode(&bytes).as_ref(), Ok(&b));
        for n in [0, 7, 8, 30, 59, 60, 61, 1000, bytes.len() / 2, bytes.len() - 1] {
            assert!(matches!(decode(&bytes[..n]), Err(FormatError::Truncated { .. })), "prefix of {n} bytes");
        }
        let mut bad = bytes.clone();
        bad[0] = b'G';
        assert_eq!(decode(&bad), Err(FormatError::BadMagic));
        let mut bad = bytes.clone();
        bad[8] = 9;
        assert_eq!(decode(&bad), Err(FormatError::Version(9)));
        let mut bad = bytes.clone();
        let k = bytes.len() - 20;
        bad[k] ^= 0x10;
        assert!(decode(&bad).is_err());
        let mut long = bytes.clone();
        long.extend_from_slice(&[0; 3]);
        assert_eq!(decode(&long), Err(FormatError::Trailing(3)));
        // Through a file: the error names it.
        let path = std::env::temp_dir().join(format!("freeform-btf-test-{}.btf", std::process::id()));
        std::fs::write(&path, &bytes[..100]).expect("temp file");
        let e = read(&path).expect_err("truncated file");
        assert!(e.to_string().contains(&path.display().to_string()) && e.to_string().contains("truncated"), "{e}");
        write(&path, &b).expect("write");
        assert_eq!(read(&path).ok().as_ref(), Some(&b));
        let _ = std::fs::remove_file(&path);
    }
}
