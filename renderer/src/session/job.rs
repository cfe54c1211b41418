//! A unit of work: one tile of one generation, either a coarse preview or one pass of
//! samples, and the context a generation's tiles are traced in. The same [`GenContext::run`]
//! runs in the session's own threads and in worker processes, so the bits agree.

use std::sync::Arc;

use glam::Vec3;

use crate::camera::Camera;
use crate::integrator::Integrator;
use crate::interleave::trace_tile_interleaved;
use crate::pixel_aux::PixelAux;
use crate::render::{FrameSetup, tile_count, tile_rect, trace_aux, trace_tile};
use crate::scene::Scene;
use crate::trace_scene::TraceScene;

/// What the session renders: image size, the samples per pixel to converge to, how many
/// samples one pass adds, whether a coarse preview comes first after every change, and the
/// block size of interleaved sampling with the discontinuity buffer ([`crate::interleave`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SessionSettings {
    pub width: u32,
    pub height: u32,
    pub samples_per_pixel: u32,
    pub samples_per_pass: u32,
    pub preview: bool,
    /// 0: every pixel uses its own light samples, unfiltered; 3 or 5: interleaved over
    /// `3 x 3` or `5 x 5` blocks and filtered.
    pub interleave: u32,
    /// With interleaving: camera rays per sample at pixels on a discontinuity (1 to
    /// [`crate::interleave::MAX_EDGE_RAYS`]; 1: as everywhere else).
    pub edge_rays: u32,
    /// What the passes are traced with once the view rests; the preview is always direct.
    /// Path tracing takes no interleaving (see [`SessionSettings::normalized`]).
    pub integrator: Integrator,
}

impl SessionSettings {
    pub fn new(width: u32, height: u32, samples_per_pixel: u32) -> Self {
        Self {
            width,
            height,
            samples_per_pixel: samples_per_pixel.max(1),
            samples_per_pass: 1,
            preview: true,
            interleave: 0,
            edge_rays: 1,
            integrator: Integrator::Direct,
        }
    }

    /// These settings as the session runs them: the path-traced passes take no interleaved
    /// sampling (its filter smooths the direct light of one bounce).
    pub fn normalized(self) -> Self {
        match self.integrator {
            Integrator::Direct => self,
            Integrator::Path => Self { interleave: 0, edge_rays: 1, ..self },
        }
    }

    pub fn passes(&self) -> u32 {
        self.samples_per_pixel.max(1).div_ceil(self.samples_per_pass.max(1))
    }

    /// Samples `start..start + count` of pass `pass`.
    pub fn pass_samples(&self, pass: u32) -> (u32, u32) {
        let per = self.samples_per_pass.max(1);
        let start = pass.saturating_mul(per);
        (start, per.min(self.samples_per_pixel.max(1).saturating_sub(start)))
    }

    pub fn tiles(&self) -> u32 {
        tile_count(self.width, self.height)
    }

    /// How many jobs of `kind` make the whole image.
    pub fn jobs(&self, kind: JobKind) -> u32 {
        match kind {
            JobKind::Preview { stride } => crate::render::preview_tile_count(self.width, self.height, stride),
            JobKind::Pass { .. } => self.tiles(),
        }
    }

    /// The pixels job `tile` of `kind` covers.
    pub fn rect(&self, kind: JobKind, tile: u32) -> crate::render::TileRect {
        match kind {
            JobKind::Preview { stride } => crate::render::preview_tile_rect(tile, self.width, self.height, stride),
            JobKind::Pass { .. } => tile_rect(tile, self.width, self.height),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JobKind {
    /// One ray per `stride x stride` block of the image, on the preview's budget
    /// ([`crate::interleave::trace_preview`]): the frame shown while the view moves.
    Preview { stride: u32 },
    /// Pass `pass` of the samples (see [`SessionSettings::pass_samples`]).
    Pass { pass: u32 },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Job {
    pub generation: u64,
    pub tile: u32,
    pub kind: JobKind,
}

/// A traced job: per pixel the sum of the pass's samples, and for pass 0 the per-pixel
/// auxiliary data; for a preview, the same per point of its grid.
#[derive(Clone, Debug, PartialEq)]
pub struct TileResult {
    pub job: Job,
    pub values: Vec<Vec3>,
    pub aux: Vec<PixelAux>,
    /// With interleaving, and always for a preview: per pixel (or grid point) the sums of the first surface's environment
    /// light without texture and of the texture factor ([`crate::shade::Split`]) over the
    /// samples on the pixel centre's surface, and how many those are
    /// ([`crate::interleave::TileSums`]); empty otherwise.
    pub light: Vec<Vec3>,
    pub albedo: Vec<Vec3>,
    pub cover: Vec<f32>,
    /// Primary samples traced.
    pub samples: u64,
}

/// What a generation is: the camera and settings (the scene travels separately).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameSpec {
    pub generation: u64,
    pub camera: Camera,
    pub settings: SessionSettings,
}

/// Everything needed to trace a generation's jobs.
pub struct GenContext {
    pub spec: FrameSpec,
    pub setup: FrameSetup,
    pub trace: Arc<TraceScene>,
    pub scene: Arc<Scene>,
}

impl GenContext {
    pub fn new(spec: FrameSpec, trace: Arc<TraceScene>, scene: Arc<Scene>) -> Self {
        let s = spec.settings;
        let setup = FrameSetup::new(&scene, &spec.camera, s.width, s.height, s.samples_per_pixel);
        Self { spec, setup, trace, scene }
    }

    /// Whether `job` belongs to this generation and names a real tile and pass.
    pub fn accepts(&self, job: &Job) -> bool {
        let s = &self.spec.settings;
        job.generation == self.spec.generation
            && job.tile < s.jobs(job.kind)
            && match job.kind {
                JobKind::Preview { stride } => (1..=crate::render::TILE).contains(&stride),
                JobKind::Pass { pass } => pass < s.passes(),
            }
    }

    pub fn run(&self, job: Job) -> TileResult {
        let s = &self.spec.settings;
        let r = s.rect(job.kind, job.tile);
        let (ts, scene, f) = (&*self.trace, &*self.scene, &self.setup);
        match job.kind {
            JobKind::Preview { stride } => {
                let t = crate::interleave::trace_preview(ts, scene, f, r, stride);
                let (light, albedo, cover, aux, samples) = (t.light, t.albedo, t.cover, t.aux, t.rays);
                TileResult { job, values: t.color, aux, light, albedo, cover, samples }
            }
            JobKind::Pass { pass } => {
                let (start, count) = s.pass_samples(pass);
                if s.integrator == Integrator::Path {
                    let samples = r.pixels() as u64 * count as u64;
                    let aux = if pass == 0 { trace_aux(ts, scene, f, r) } else { Vec::new() };
                    let values = crate::integrator::trace_tile(ts, scene, f, r, start, count);
                    TileResult { job, values, aux, light: Vec::new(), albedo: Vec::new(), cover: Vec::new(), samples }
                } else if s.interleave > 1 {
                    // Every pass needs the pixel centres; pass 0 sends them.
                    let t = trace_tile_interleaved(ts, scene, f, r, start, count, s.interleave, s.edge_rays);
                    let aux = if pass == 0 { t.aux } else { Vec::new() };
                    let (light, albedo, cover, samples) = (t.light, t.albedo, t.cover, t.rays);
                    TileResult { job, values: t.color, aux, light, albedo, cover, samples }
                } else {
                    let samples = r.pixels() as u64 * count as u64;
                    let aux = if pass == 0 { trace_aux(ts, scene, f, r) } else { Vec::new() };
                    let values = trace_tile(ts, scene, f, r, start, count);
                    TileResult { job, values, aux, light: Vec::new(), albedo: Vec::new(), cover: Vec::new(), samples }
                }
            }
        }
    }
}
