//! The worker protocol: length-prefixed binary messages over a byte stream (a worker's stdin
//! and stdout, locally or through `ssh`).
//!
//! A frame is `u32 length` (little-endian, of what follows) then `u8 tag` and the payload in
//! the [`super::wire`] encoding. The session opens with [`ToWorker::Hello`], the worker answers
//! [`FromWorker::Hello`]; both start with the magic `FFWK` and the protocol version, so a
//! worker of another version is recognised and refused before anything else is read. Then:
//! the scene once (with its content hash; the worker keeps it and what it builds of it), its
//! shading alone after a shading edit ([`ToWorker::Shading`]), a [`FrameSpec`] per
//! generation, and tile requests, each answered by a tile result or a "skipped" notice (the
//! tile's generation was already superseded when the worker came to it).

use std::io::{self, Read, Write};

use glam::Vec3;

use crate::pixel_aux::PixelAux;
use crate::trace_scene::GeometrySettings;

use super::job::{FrameSpec, Job, JobKind, SessionSettings, TileResult};
use super::wire::{WireError, WireReader, WireWriter, content_hash, f32_at, u32_at};
use crate::codec;

/// Bumped on every change to the messages.
pub const PROTOCOL_VERSION: u32 = 16;
pub const MAGIC: [u8; 4] = *b"FFWK";
/// Larger frames are refused unread (a scene of 320,000 patches is about 125 MB).
pub const MAX_FRAME: u64 = 1 << 31;
/// A worker's messages are tile results at most (a 1024 x 1024 tile is 52 MB): a larger
/// length is not a worker speaking the protocol (text on its output, say) and is refused
/// before anything is allocated.
pub const MAX_FROM_WORKER: u64 = 1 << 26;

#[derive(Debug, thiserror::Error)]
pub enum ProtocolError {
    #[error("i/o: {0}")]
    Io(#[from] io::Error),
    #[error("{0}")]
    Wire(#[from] WireError),
    #[error("a frame of {0} bytes is over the limit")]
    TooLarge(u64),
    #[error("unknown message tag {0}")]
    UnknownTag(u8),
    #[error("the stream does not start with the FFWK magic: not a freeform worker")]
    BadMagic,
    #[error("an empty frame")]
    Empty,
    #[error("a tile result whose checksum does not match its bytes (corrupted on the way)")]
    Checksum,
    #[error("a tile result with a non-finite {0}")]
    NonFinite(&'static str),
}

#[derive(Clone, Debug, PartialEq)]
pub enum ToWorker {
    Hello {
        version: u32,
    },
    Scene {
        hash: u64,
        geometry: GeometrySettings,
        bytes: Vec<u8>,
    },
    /// New shading ([`crate::codec::encode_shading`]) on the geometry of the
    /// scene `geometry` names (the hash of the last `Scene`): the worker keeps what it built.
    /// `hash` ([`shading_hash`]) names the result. With `keep_btfs` the shading comes without
    /// BTFs (megabytes each) and takes those of that `Scene`.
    Shading {
        hash: u64,
        geometry: u64,
        keep_btfs: bool,
        bytes: Vec<u8>,
    },
    Frame {
        scene_hash: u64,
        spec: FrameSpec,
    },
    Tile(Job),
    Bye,
}

#[derive(Clone, Debug, PartialEq)]
pub enum FromWorker {
    Hello {
        version: u32,
        threads: u32,
    },
    SceneReady {
        hash: u64,
        build_seconds: f64,
    },
    Tile(TileResult),
    Skipped(Job),
    /// The worker could not do what was asked (a scene that does not decode, say).
    Error(String),
}

/// The name of the scene made of geometry `geometry` (a scene's hash) and shading `bytes`
/// (with that scene's BTFs if `keep_btfs`).
pub fn shading_hash(geometry: u64, keep_btfs: bool, bytes: &[u8]) -> u64 {
    content_hash(bytes) ^ geometry.rotate_left(29).wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ keep_btfs as u64
}

/// Writes one frame.
pub fn write_frame(w: &mut impl Write, payload: &[u8]) -> io::Result<()> {
    w.write_all(&(payload.len() as u32).to_le_bytes())?;
    w.write_all(payload)
}

/// Reads one frame of at most `max` bytes; `None` at a clean end of the stream (before a
/// length). Memory grows with the bytes that arrive, not with the length a frame claims.
pub fn read_frame(r: &mut impl Read, max: u64) -> Result<Option<Vec<u8>>, ProtocolError> {
    let mut len = [0u8; 4];
    let mut got = 0;
    while got < 4 {
        match r.read(&mut len[got..]) {
            Ok(0) if got == 0 => return Ok(None),
            Ok(0) => return Err(io::Error::from(io::ErrorKind::UnexpectedEof).into()),
            Ok(n) => got += n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e.into()),
        }
    }
    let n = u32::from_le_bytes(len) as u64;
    if n > max {
        return Err(ProtocolError::TooLarge(n));
    }
    if n == 0 {
        return Err(ProtocolError::Empty);
    }
    let mut buf = Vec::with_capacity((n as usize).min(1 << 20));
    r.take(n).read_to_end(&mut buf)?;
    if buf.len() as u64 != n {
        return Err(io::Error::from(io::ErrorKind::UnexpectedEof).into());
    }
    Ok(Some(buf))
}

fn put_job(w: &mut WireWriter, j: &Job) {
    w.u64(j.generation);
    w.u32(j.tile);
    match j.kind {
        JobKind::Preview { stride } => {
            w.u8(0);
            w.u32(stride);
        }
        JobKind::Pass { pass } => {
            w.u8(1);
            w.u32(pass);
        }
    }
}

fn get_job(r: &mut WireReader) -> Result<Job, WireError> {
    let generation = r.u64("job generation")?;
    let tile = r.u32("job tile")?;
    let kind = match r.u8("job kind")? {
        0 => JobKind::Preview { stride: r.u32("preview stride")? },
        1 => JobKind::Pass { pass: r.u32("pass")? },
        k => return Err(WireError::Invalid { what: "job kind", value: k as u64 }),
    };
    Ok(Job { generation, tile, kind })
}

fn hello(w: &mut WireWriter, version: u32) {
    w.u8(0);
    w.buf.extend_from_slice(&MAGIC);
    w.u32(version);
}

fn get_hello(r: &mut WireReader) -> Result<u32, ProtocolError> {
    let m = [r.u8("magic")?, r.u8("magic")?, r.u8("magic")?, r.u8("magic")?];
    if m != MAGIC {
        return Err(ProtocolError::BadMagic);
    }
    Ok(r.u32("protocol version")?)
}

impl ToWorker {
    pub fn encode(&self) -> Vec<u8> {
        let mut w = WireWriter::default();
        match self {
            ToWorker::Hello { version } => hello(&mut w, *version),
            ToWorker::Scene { hash, geometry, bytes } => {
                w.buf.reserve(bytes.len() + 128);
                w.u8(1);
                w.u64(*hash);
                w.bytes(&codec::encode(geometry));
                w.bytes(bytes);
            }
            ToWorker::Frame { scene_hash, spec } => {
                w.u8(2);
                w.u64(*scene_hash);
                w.u64(spec.generation);
                w.bytes(&codec::encode(&spec.camera));
                let SessionSettings {
                    width,
                    height,
                    samples_per_pixel,
                    samples_per_pass,
                    preview,
                    interleave,
                    edge_rays,
                    integrator,
                } = spec.settings;
                [width, height, samples_per_pixel, samples_per_pass].into_iter().for_each(|v| w.u32(v));
                w.u8(preview as u8);
                w.u32(interleave);
                // Clamped as the tracer clamps it, so workers trace what local threads do.
                w.u32(edge_rays.clamp(1, crate::interleave::MAX_EDGE_RAYS));
                w.u8(integrator.code());
            }
            ToWorker::Tile(j) => {
                w.u8(3);
                put_job(&mut w, j);
            }
            ToWorker::Bye => w.u8(4),
            ToWorker::Shading { hash, geometry, keep_btfs, bytes } => {
                w.buf.reserve(bytes.len() + 32);
                w.u8(5);
                w.u64(*hash);
                w.u64(*geometry);
                w.u8(*keep_btfs as u8);
                w.bytes(bytes);
            }
        }
        w.buf
    }

    pub fn decode(frame: &[u8]) -> Result<Self, ProtocolError> {
        let mut r = WireReader::new(frame);
        let m = match r.u8("tag")? {
            0 => return Ok(ToWorker::Hello { version: get_hello(&mut r)? }),
            1 => ToWorker::Scene {
                hash: r.u64("scene hash")?,
                geometry: codec::decode::<GeometrySettings>(r.bytes("geometry settings")?, "geometry settings")?
                    .clamped(),
                bytes: r.bytes("scene")?.to_vec(),
            },
            2 => {
                let scene_hash = r.u64("scene hash")?;
                let generation = r.u64("generation")?;
                let camera = codec::decode(r.bytes("camera")?, "camera")?;
                let settings = SessionSettings {
                    width: r.u32("width")?.clamp(1, 1 << 15),
                    height: r.u32("height")?.clamp(1, 1 << 15),
                    samples_per_pixel: r.u32("spp")?.max(1),
                    samples_per_pass: r.u32("spp per pass")?.max(1),
                    preview: r.bool("preview")?,
                    interleave: match r.u32("interleave")? {
                        b if crate::interleave::valid_block(b) => b,
                        b => return Err(WireError::Invalid { what: "interleave block", value: b as u64 }.into()),
                    },
                    edge_rays: match r.u32("edge rays")? {
                        k if (1..=crate::interleave::MAX_EDGE_RAYS).contains(&k) => k,
                        k => return Err(WireError::Invalid { what: "edge rays", value: k as u64 }.into()),
                    },
                    integrator: {
                        let c = r.u8("integrator")?;
                        crate::integrator::Integrator::from_code(c)
                            .ok_or(WireError::Invalid { what: "integrator", value: c as u64 })?
                    },
                };
                ToWorker::Frame { scene_hash, spec: FrameSpec { generation, camera, settings } }
            }
            3 => ToWorker::Tile(get_job(&mut r)?),
            4 => ToWorker::Bye,
            5 => ToWorker::Shading {
                hash: r.u64("scene hash")?,
                geometry: r.u64("geometry hash")?,
                keep_btfs: r.bool("keep BTFs")?,
                bytes: r.bytes("shading")?.to_vec(),
            },
            t => return Err(ProtocolError::UnknownTag(t)),
        };
        r.finish()?;
        Ok(m)
    }
}

impl FromWorker {
    pub fn encode(&self) -> Vec<u8> {
        let mut w = WireWriter::default();
        match self {
            FromWorker::Hello { version, threads } => {
                hello(&mut w, *version);
                w.u32(*threads);
            }
            FromWorker::SceneReady { hash, build_seconds } => {
                w.u8(1);
                w.u64(*hash);
                w.f64(*build_seconds);
            }
            FromWorker::Tile(t) => {
                w.buf.reserve(40 + t.values.len() * 12 + t.aux.len() * 24);
                w.u8(2);
                put_job(&mut w, &t.job);
                w.u64(t.samples);
                w.u64(t.values.len() as u64);
                t.values.iter().for_each(|v| w.vec3(*v));
                for v in [&t.light, &t.albedo] {
                    w.u64(v.len() as u64);
                    v.iter().for_each(|x| w.vec3(*x));
                }
                w.u64(t.cover.len() as u64);
                t.cover.iter().for_each(|x| w.f32(*x));
                w.u64(t.aux.len() as u64);
                for a in &t.aux {
                    let PixelAux { depth, normal, material, patch } = *a;
                    w.f32(depth);
                    w.vec3(normal);
                    w.u32(material);
                    w.u32(patch);
                }
                // The pixels' checksum: a flipped bit on the way is a fault, not an image.
                let h = content_hash(&w.buf);
                w.u64(h);
            }
            FromWorker::Skipped(j) => {
                w.u8(3);
                put_job(&mut w, j);
            }
            FromWorker::Error(e) => {
                w.u8(4);
                w.str(e);
            }
        }
        w.buf
    }

    pub fn decode(frame: &[u8]) -> Result<Self, ProtocolError> {
        let frame = match frame {
            [2, ..] if frame.len() >= 9 => {
                let (body, sum) = frame.split_at(frame.len() - 8);
                if content_hash(body).to_le_bytes() != sum {
                    return Err(ProtocolError::Checksum);
                }
                body
            }
            [2, ..] => return Err(ProtocolError::Checksum),
            _ => frame,
        };
        let mut r = WireReader::new(frame);
        let m = match r.u8("tag")? {
            0 => {
                let version = get_hello(&mut r)?;
                if version != PROTOCOL_VERSION {
                    // Another version's hello may go on differently: the version is enough.
                    return Ok(FromWorker::Hello { version, threads: 0 });
                }
                FromWorker::Hello { version, threads: r.u32("threads")? }
            }
            1 => FromWorker::SceneReady { hash: r.u64("scene hash")?, build_seconds: r.f64("build seconds")? },
            2 => {
                let job = get_job(&mut r)?;
                let samples = r.u64("samples")?;
                // Whole blocks at once: results are most of the bytes on the pipes.
                let mut vec3s = |what: &'static str| -> Result<Vec<Vec3>, WireError> {
                    let n = r.count(12, what)?;
                    Ok(r.records(n, 12, what)?.map(|c| Vec3::new(f32_at(c, 0), f32_at(c, 4), f32_at(c, 8))).collect())
                };
                let values = vec3s("tile values")?;
                let light = vec3s("tile light")?;
                let albedo = vec3s("tile albedo")?;
                let n = r.count(4, "tile cover")?;
                let cover = r.records(n, 4, "tile cover")?.map(|c| f32_at(c, 0)).collect();
                let n = r.count(24, "tile aux")?;
                let aux = r
                    .records(n, 24, "tile aux")?
                    .map(|c| PixelAux {
                        depth: f32_at(c, 0),
                        normal: Vec3::new(f32_at(c, 4), f32_at(c, 8), f32_at(c, 12)),
                        material: u32_at(c, 16),
                        patch: u32_at(c, 20),
                    })
                    .collect();
                let t = TileResult { job, values, aux, light, albedo, cover, samples };
                check_finite(&t)?;
                FromWorker::Tile(t)
            }
            3 => FromWorker::Skipped(get_job(&mut r)?),
            4 => FromWorker::Error(r.str("error")?),
            t => return Err(ProtocolError::UnknownTag(t)),
        };
        r.finish()?;
        Ok(m)
    }
}

/// A worker's pixels must be finite (a background pixel's depth is infinite, never NaN).
fn check_finite(t: &TileResult) -> Result<(), ProtocolError> {
    let finite = |v: &[Vec3]| v.iter().all(|x| x.is_finite());
    for (v, what) in [(&t.values, "value"), (&t.light, "light"), (&t.albedo, "albedo")] {
        if !finite(v) {
            return Err(ProtocolError::NonFinite(what));
        }
    }
    if !t.cover.iter().all(|c| c.is_finite()) {
        return Err(ProtocolError::NonFinite("coverage"));
    }
    if !t.aux.iter().all(|a| a.normal.is_finite() && !a.depth.is_nan()) {
        return Err(ProtocolError::NonFinite("depth or normal"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::camera::Camera;

    #[test]
    fn messages_round_trip_through_frames() {
        let spec = FrameSpec {
            generation: 7,
            camera: Camera::look_at(DVec3::Z, DVec3::ZERO, DVec3::Y, 40.0),
            settings: SessionSettings {
                interleave: 3,
                edge_rays: 4,
                integrator: crate::integrator::Integrator::Path,
                ..SessionSettings::new(64, 48, 4)
            },
        };
        let job = Job { generation: 7, tile: 3, kind: JobKind::Pass { pass: 2 } };
        let to = [
            ToWorker::Hello { version: PROTOCOL_VERSION },
            ToWorker::Scene { hash: 9, geometry: GeometrySettings::default(), bytes: vec![1, 2, 3] },
            ToWorker::Shading { hash: 11, geometry: 9, keep_btfs: true, bytes: vec![4, 5] },
            ToWorker::Frame { scene_hash: 9, spec },
            ToWorker::Tile(job),
            ToWorker::Bye,
        ];
        let from = [
            FromWorker::Hello { version: PROTOCOL_VERSION, threads: 2 },
            FromWorker::SceneReady { hash: 9, build_seconds: 0.5 },
            FromWorker::Tile(TileResult {
                job,
                values: vec![Vec3::ONE, Vec3::X],
                aux: vec![PixelAux::BACKGROUND],
                light: vec![Vec3::Y, Vec3::Z],
                albedo: vec![Vec3::ONE, Vec3::splat(0.5)],
                cover: vec![3.0, 0.0],
                samples: 8,
            }),
            FromWorker::Skipped(job),
            FromWorker::Error("no".into()),
        ];
        let mut stream = Vec::new();
        for m in &to {
            write_frame(&mut stream, &m.encode()).expect("write");
        }
        let mut r = &stream[..];
        for m in &to {
            let f = read_frame(&mut r, MAX_FRAME).expect("read").expect("frame");
            assert_eq!(&ToWorker::decode(&f).expect("decode"), m);
        }
        assert!(read_frame(&mut r, MAX_FRAME).expect("eof").is_none());
        for m in &from {
            assert_eq!(&FromWorker::decode(&m.encode()).expect("decode"), m);
        }
    }

    #[test]
    fn garbage_is_an_error() {
        assert!(matches!(FromWorker::decode(&[0, b'X', b'Y', b'Z', b'W', 1, 0, 0, 0]), Err(ProtocolError::BadMagic)));
        assert!(matches!(FromWorker::decode(&[99]), Err(ProtocolError::UnknownTag(99))));
        let mut r: &[u8] = &[0xff, 0xff, 0xff, 0xff, 1];
        assert!(matches!(read_frame(&mut r, MAX_FRAME), Err(ProtocolError::TooLarge(_))));
        let mut r: &[u8] = &[8, 0, 0, 0, 1, 2];
        assert!(matches!(read_frame(&mut r, MAX_FRAME), Err(ProtocolError::Io(_))));
        // A worker printing text: "hell" claims 1.8 GB; refused before any allocation.
        let mut r: &[u8] = b"hello, world\n";
        assert!(matches!(read_frame(&mut r, MAX_FROM_WORKER), Err(ProtocolError::TooLarge(0x6c6c_6568))));
    }

    #[test]
    fn corrupted_or_non_finite_tiles_are_refused() {
        let tile = |v: f32| {
            FromWorker::Tile(TileResult {
                job: Job { generation: 1, tile: 0, kind: JobKind::Pass { pass: 0 } },
                values: vec![Vec3::splat(v), Vec3::ONE],
                aux: vec![PixelAux::BACKGROUND, PixelAux::BACKGROUND],
                light: vec![Vec3::ONE; 2],
                albedo: vec![Vec3::ONE; 2],
                cover: vec![1.0; 2],
                samples: 1,
            })
        };
        let good = tile(0.5).encode();
        assert_eq!(FromWorker::decode(&good).expect("decode"), tile(0.5));
        // Every single flipped bit of the payload is caught.
        for byte in 0..good.len() {
            for bit in 0..8 {
                let mut bad = good.clone();
                bad[byte] ^= 1 << bit;
                assert!(FromWorker::decode(&bad).is_err(), "flip {byte}.{bit} passed");
            }
        }
        assert!(matches!(FromWorker::decode(&tile(f32::NAN).encode()), Err(ProtocolError::NonFinite("value"))));
        assert!(matches!(FromWorker::decode(&tile(f32::INFINITY).encode()), Err(ProtocolError::NonFinite("value"))));
    }

    #[test]
    fn another_version_is_read_as_its_version() {
        let m = FromWorker::Hello { version: 999, threads: 1 };
        assert_eq!(FromWorker::decode(&m.encode()).expect("decode"), FromWorker::Hello { version: 999, threads: 0 });
    }
}
