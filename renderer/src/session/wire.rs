//! The worker protocol's message framing and the build cache's flat arrays in little-endian
//! binary: [`WireWriter`], [`WireReader`] and a content hash. Scenes, shading, cameras and
//! settings inside them are encoded by [`crate::codec`].
//!
//! Every read checks its length, so a truncated or malicious buffer gives a [`WireError`],
//! never a panic.

use glam::{DVec3, Vec3};

use crate::sampling::mix64;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum WireError {
    #[error("the message ends early: {what} needs {need} more bytes, {left} are left")]
    Truncated { what: &'static str, need: usize, left: usize },
    #[error("{what} has the invalid value {value}")]
    Invalid { what: &'static str, value: u64 },
    #[error("{0} trailing bytes after the message")]
    Trailing(usize),
    #[error("{what}: {reason}")]
    Rejected { what: &'static str, reason: String },
}

/// Appends little-endian values to a buffer.
#[derive(Default)]
pub struct WireWriter {
    pub buf: Vec<u8>,
}

impl WireWriter {
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    pub fn u32(&mut self, v: u32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f32(&mut self, v: f32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn dvec3(&mut self, v: DVec3) {
        v.to_array().into_iter().for_each(|c| self.f64(c));
    }
    pub fn vec3(&mut self, v: Vec3) {
        v.to_array().into_iter().for_each(|c| self.f32(c));
    }
    pub fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.buf.extend_from_slice(b);
    }
    pub fn str(&mut self, s: &str) {
        self.bytes(s.as_bytes());
    }
}

/// Reads little-endian values from a buffer, checking every length.
pub struct WireReader<'a> {
    buf: &'a [u8],
}

/// Little-endian `f32` at `k` in a record.
#[inline]
pub fn f32_at(rec: &[u8], k: usize) -> f32 {
    let mut a = [0u8; 4];
    a.copy_from_slice(&rec[k..k + 4]);
    f32::from_le_bytes(a)
}

/// Little-endian `u32` at `k` in a record.
#[inline]
pub fn u32_at(rec: &[u8], k: usize) -> u32 {
    let mut a = [0u8; 4];
    a.copy_from_slice(&rec[k..k + 4]);
    u32::from_le_bytes(a)
}

impl<'a> WireReader<'a> {
    pub fn new(buf: &'a [u8]) -> Self {
        Self { buf }
    }
    pub fn left(&self) -> usize {
        self.buf.len()
    }
    fn take(&mut self, n: usize, what: &'static str) -> Result<&'a [u8], WireError> {
        if self.buf.len() < n {
            return Err(WireError::Truncated { what, need: n, left: self.buf.len() });
        }
        let (a, b) = self.buf.split_at(n);
        self.buf = b;
        Ok(a)
    }
    fn array<const N: usize>(&mut self, what: &'static str) -> Result<[u8; N], WireError> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N, what)?);
        Ok(a)
    }
    pub fn u8(&mut self, what: &'static str) -> Result<u8, WireError> {
        Ok(self.array::<1>(what)?[0])
    }
    pub fn u32(&mut self, what: &'static str) -> Result<u32, WireError> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }
    pub fn u64(&mut self, what: &'static str) -> Result<u64, WireError> {
        Ok(u64::from_le_bytes(self.array(what)?))
    }
    pub fn f32(&mut self, what: &'static str) -> Result<f32, WireError> {
        Ok(f32::from_le_bytes(self.array(what)?))
    }
    pub fn f64(&mut self, what: &'static str) -> Result<f64, WireError> {
        Ok(f64::from_le_bytes(self.array(what)?))
    }
    pub fn dvec3(&mut self, what: &'static str) -> Result<DVec3, WireError> {
        Ok(DVec3::new(self.f64(what)?, self.f64(what)?, self.f64(what)?))
    }
    pub fn vec3(&mut self, what: &'static str) -> Result<Vec3, WireError> {
        Ok(Vec3::new(self.f32(what)?, self.f32(what)?, self.f32(what)?))
    }
    /// `n` records of `size` bytes each, as one checked block.
    pub fn records(
        &mut self,
        n: usize,
        size: usize,
        what: &'static str,
    ) -> Result<std::slice::ChunksExact<'a, u8>, WireError> {
        let bytes = n.checked_mul(size).ok_or(WireError::Invalid { what, value: n as u64 })?;
        Ok(self.take(bytes, what)?.chunks_exact(size.max(1)))
    }
    pub fn bool(&mut self, what: &'static str) -> Result<bool, WireError> {
        match self.u8(what)? {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(WireError::Invalid { what, value: v as u64 }),
        }
    }
    /// A count of items of at least `item_bytes` each, checked against the bytes left.
    pub fn count(&mut self, item_bytes: usize, what: &'static str) -> Result<usize, WireError> {
        let n = self.u64(what)?;
        if n.saturating_mul(item_bytes.max(1) as u64) > self.buf.len() as u64 {
            let need = n.saturating_mul(item_bytes as u64).min(usize::MAX as u64) as usize;
            return Err(WireError::Truncated { what, need, left: self.buf.len() });
        }
        Ok(n as usize)
    }
    pub fn bytes(&mut self, what: &'static str) -> Result<&'a [u8], WireError> {
        let n = self.count(1, what)?;
        self.take(n, what)
    }
    pub fn str(&mut self, what: &'static str) -> Result<String, WireError> {
        Ok(String::from_utf8_lossy(self.bytes(what)?).into_owned())
    }
    /// Everything not read yet.
    pub fn rest(&mut self) -> &'a [u8] {
        std::mem::take(&mut self.buf)
    }
    /// Checks that everything was read.
    pub fn finish(&self) -> Result<(), WireError> {
        if self.buf.is_empty() { Ok(()) } else { Err(WireError::Trailing(self.buf.len())) }
    }
}

/// A 64-bit content hash (SplitMix64's finaliser folded over 8-byte words).
pub fn content_hash(bytes: &[u8]) -> u64 {
    let mut h = 0x6a09_e667_f3bc_c908u64 ^ bytes.len() as u64;
    let mut chunks = bytes.chunks_exact(8);
    for c in &mut chunks {
        let mut w = [0u8; 8];
        w.copy_from_slice(c);
        h = mix64(h ^ u64::from_le_bytes(w)).wrapping_add(0x9e37_79b9_7f4a_7c15);
    }
    for &b in chunks.remainder() {
        h = mix64(h ^ b as u64);
    }
    h
}
