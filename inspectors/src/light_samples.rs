//! The light-sample inspector (paper section 4.1): the environment map, tone mapped and
//! downsampled to a texture, in world azimuth (the map's rotation shifts it), with its `N`
//! progressive directional light samples as markers; the first `k` (the set the renderer
//! uses, each scaled by `N / k`) highlighted, marker area by the power each carries. `N`, `k`
//! and the rotation are edited through [`Command`]s.
//!
//! The markers show the canonical (unscrambled) set, or, with [`LightSampleView::draw`] set,
//! the set the renderer actually draws for one camera sample of one pixel (scrambled for that
//! pixel and sample; with interleaving, the whole set of the pixel's block with the pixel's
//! own part highlighted).

use std::f64::consts::{PI, TAU};

use egui::{Color32, Pos2, Rect, Sense, Stroke, TextureHandle, TextureOptions, Vec2};
use glam::{DVec3, Vec3};
use renderer::environment::samples::LightSample;
use renderer::environment::{EnvMap, luminance};
use renderer::scene::Environment;
use renderer::tonemap::{Operator, ToneMap};

use crate::Command;

/// The texture's largest width.
const MAX_WIDTH: u32 = 512;
/// Largest `N` the panel offers.
pub const MAX_SAMPLES: u32 = 1 << 16;

/// The map averaged down to at most `MAX_WIDTH` columns (box filter, whole texels), tone
/// mapped to sRGB.
fn thumbnail(map: &EnvMap, exposure_ev: f32) -> egui::ColorImage {
    let f = map.width.div_ceil(MAX_WIDTH).max(1);
    let (w, h) = (map.width.div_ceil(f), map.height.div_ceil(f));
    let mut px = vec![Vec3::ZERO; (w * h) as usize];
    for y in 0..h {
        for x in 0..w {
            let (mut sum, mut n) = (Vec3::ZERO, 0.0f32);
            for yy in y * f..((y + 1) * f).min(map.height) {
                for xx in x * f..((x + 1) * f).min(map.width) {
                    sum += map.texels[(yy * map.width + xx) as usize];
                    n += 1.0;
                }
            }
            px[(y * w + x) as usize] = sum / n.max(1.0) * map.intensity;
        }
    }
    let tm = ToneMap { operator: Operator::Reinhard { white: 4.0 }, exposure_ev, auto_exposure: true };
    egui::ColorImage::from_rgb([w as usize, h as usize], &tm.to_srgb8(&px))
}

/// World-space map position `(s, t)` in `[0, 1)^2` of direction `d` (the map's frame with no
/// rotation: column 0 looks along -z).
pub fn world_position(d: DVec3) -> (f64, f64) {
    let d = d.normalize_or(DVec3::Y);
    ((d.x.atan2(-d.z) / TAU).rem_euclid(1.0), d.y.clamp(-1.0, 1.0).acos() / PI)
}

/// Statistics of the sample set against the map.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SampleStats {
    /// Luminance of the sum of all `N` powers and of the map's integral.
    pub power_sum: f64,
    pub integral: f64,
    /// Irradiance on an upward-facing plane from all `N` and from the first `k` (scaled).
    pub irradiance_n: f64,
    pub irradiance_k: f64,
}

fn lum(v: DVec3) -> f64 {
    luminance(v.as_vec3()) as f64
}

/// The panel's state.
pub struct LightSampleView {
    pub n: u32,
    pub k: u32,
    /// Rotation in degrees, as edited.
    pub rotation_degrees: f64,
    /// Display exposure of the map, stops (the view only).
    pub exposure_ev: f32,
    /// The sample under the cursor.
    pub hovered: Option<usize>,
    /// The map's screen rectangle in the last frame.
    pub canvas: Option<Rect>,
    seen: Option<(u32, f64)>,
    texture: Option<(usize, f32, TextureHandle)>,
    samples: Option<Shown>,
    pub stats: SampleStats,
    /// Show the renderer's draw for this camera sample instead of the canonical set.
    pub draw: Option<Draw>,
    /// The interleaving block size the renderer uses (0: off), for [`Self::draw`].
    pub block: u32,
}

/// The samples on show and what they were made for: the map (by address), `N`, the
/// rotation and the draw.
struct Shown {
    map: usize,
    n: u32,
    rotation: f64,
    draw: Option<Draw>,
    samples: Vec<LightSample>,
}

/// One camera sample of one pixel, whose light samples the view shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Draw {
    pub x: u32,
    pub y: u32,
    pub sample: u32,
    /// The interleaving block size it was drawn with (0: off).
    pub block: u32,
}

impl Draw {
    fn pick(&self) -> renderer::shade::LightPick {
        renderer::interleave::light_pick(self.x, self.y, self.sample, self.block)
    }
}

impl std::fmt::Debug for LightSampleView {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LightSampleView").field("n", &self.n).field("k", &self.k).finish_non_exhaustive()
    }
}

impl Default for LightSampleView {
    fn default() -> Self {
        Self::new(256)
    }
}

impl LightSampleView {
    /// A view of `n` samples; `k` and the rotation follow the environment until edited.
    pub fn new(n: u32) -> Self {
        Self {
            n: n.clamp(1, MAX_SAMPLES),
            k: 1,
            rotation_degrees: 0.0,
            exposure_ev: 0.0,
            hovered: None,
            canvas: None,
            seen: None,
            texture: None,
            samples: None,
            stats: SampleStats::default(),
            draw: None,
            block: 0,
        }
    }

    /// The samples shown (the canonical `N`, or the renderer's whole draw), in the
    /// environment's current rotation.
    pub fn samples(&self) -> &[LightSample] {
        self.samples.as_ref().map(|s| s.samples.as_slice()).unwrap_or(&[])
    }

    /// Which of [`Self::samples`] are highlighted: the first `k`, or the drawn pixel's part.
    pub fn highlighted(&self) -> std::ops::Range<usize> {
        match self.draw {
            Some(d) => d.pick().part(self.k as usize),
            None => 0..(self.k as usize).min(self.samples().len()),
        }
    }

    /// Where sample `i` is drawn in the last frame.
    pub fn marker_position(&self, i: usize) -> Option<Pos2> {
        let r = self.canvas?;
        let (s, t) = world_position(self.samples().get(i)?.dir);
        Some(Pos2::new(r.left() + s as f32 * r.width(), r.top() + t as f32 * r.height()))
    }

    /// Adopts the environment's `k` and rotation when they change (the panel's own edits
    /// arrive there a frame later, as the same values).
    fn sync(&mut self, env: &Environment) {
        let now = (env.samples, env.map.rotation);
        if self.seen != Some(now) {
            self.k = env.samples.max(1);
            self.n = self.n.max(self.k).min(MAX_SAMPLES);
            self.k = self.k.min(self.n);
            // 0 to 360, as scene files give it (260 stays 260, not a clamped 180).
            self.rotation_degrees = env.map.rotation.to_degrees().rem_euclid(360.0);
            self.seen = Some(now);
        }
    }

    fn refresh(&mut self, ui: &egui::Ui, env: &Environment) {
        let key = std::sync::Arc::as_ptr(&env.map) as usize;
        if !matches!(&self.texture, Some((k, e, _)) if *k == key && *e == self.exposure_ev) {
            let img = thumbnail(&env.map, self.exposure_ev);
            let tex = ui.ctx().load_texture("light_samples_map", img, TextureOptions::LINEAR_REPEAT);
            self.texture = Some((key, self.exposure_ev, tex));
        }
        let rot = env.map.rotation;
        if let Some(d) = &mut self.draw {
            // The renderer draws the environment's own k a camera sample.
            d.block = self.block;
            self.k = env.samples.max(1);
            self.n = self.k * d.pick().sets.max(1);
        }
        let draw = self.draw;
        if !matches!(&self.samples, Some(s) if s.map == key && s.n == self.n && s.rotation == rot && s.draw == draw) {
            let n = self.n as usize;
            let s = match draw {
                Some(d) => d.pick().samples(env, 0..n),
                None => env.distribution.samples(&env.map, n, 0, n, 0),
            };
            let power: DVec3 = s.iter().map(|x| x.power).sum();
            let up = |x: &LightSample| lum(x.power) * x.dir.y.max(0.0);
            self.stats.power_sum = lum(power);
            self.stats.integral = lum(env.map.integral());
            self.stats.irradiance_n = s.iter().map(up).sum();
            self.samples = Some(Shown { map: key, n: self.n, rotation: rot, draw, samples: s });
        }
        let hi = self.highlighted();
        let scale = self.n as f64 / self.k.max(1) as f64;
        let part = self.samples().get(hi).unwrap_or(&[]);
        self.stats.irradiance_k = part.iter().map(|x| lum(x.power) * x.dir.y.max(0.0)).sum::<f64>() * scale;
    }

    pub fn ui(&mut self, ui: &mut egui::Ui, env: &Environment) -> Vec<Command> {
        let mut out = Vec::new();
        self.sync(env);
        ui.heading("Light samples");
        let (n0, k0) = (self.n, self.k);
        ui.horizontal(|ui| {
            ui.add(egui::Slider::new(&mut self.n, 1..=MAX_SAMPLES).logarithmic(true).text("N"));
            if ui.button("Halve N").clicked() {
                self.n = (self.n / 2).max(1);
            }
            if ui.button("Double N").clicked() {
                self.n = (self.n * 2).min(MAX_SAMPLES);
            }
        });
        ui.horizontal(|ui| {
            ui.add(egui::Slider::new(&mut self.k, 1..=self.n.max(1)).logarithmic(true).text("k"));
            if ui.button("Halve k").clicked() {
                self.k = (self.k / 2).max(1);
            }
            if ui.button("Double k").clicked() {
                self.k = (self.k * 2).min(self.n);
            }
        });
        self.k = self.k.clamp(1, self.n);
        if (self.n, self.k) != (n0, k0) {
            out.push(Command::SetLightSamples { n: self.n, k: self.k });
        }
        if ui.add(egui::Slider::new(&mut self.rotation_degrees, 0.0..=360.0).text("Rotation (degrees)")).changed() {
            let r = self.rotation_degrees.to_radians();
            out.push(Command::SetEnvironmentRotation(r));
        }
        ui.add(egui::Slider::new(&mut self.exposure_ev, -8.0..=8.0).text("Display exposure (EV)"));
        let mut drawn = self.draw.is_some();
        ui.checkbox(&mut drawn, "Show the renderer's draw for one camera sample");
        match (drawn, &mut self.draw) {
            (true, None) => self.draw = Some(Draw { x: 0, y: 0, sample: 0, block: self.block }),
            (false, Some(_)) => {
                self.draw = None;
                self.seen = None;
            }
            _ => {}
        }
        if let Some(d) = &mut self.draw {
            ui.horizontal(|ui| {
                ui.label("pixel");
                ui.add(egui::DragValue::new(&mut d.x).prefix("x "));
                ui.add(egui::DragValue::new(&mut d.y).prefix("y "));
                ui.add(egui::DragValue::new(&mut d.sample).prefix("sample "));
            });
        }
        self.refresh(ui, env);
        if let Some(d) = self.draw {
            let hi = self.highlighted();
            ui.label(if d.block > 1 {
                format!(
                    "The {} directions of the {b}x{b} block's set for sample {} (pixel ({}, {}) lights its surface with {}..{}, power x {}).",
                    self.n,
                    d.sample,
                    d.x,
                    d.y,
                    hi.start,
                    hi.end,
                    d.block * d.block,
                    b = d.block
                )
            } else {
                format!("The {} directions pixel ({}, {}) is lit by in sample {}.", self.n, d.x, d.y, d.sample)
            });
        }
        let st = self.stats;
        let rel = |a: f64, b: f64| if b != 0.0 { (a - b) / b } else { 0.0 };
        ui.label(format!(
            "Sum of the {} powers {:.4} vs map integral {:.4} ({:+.2e}); upward irradiance: {} {} x {:.1} {:.4} vs all {:.4} ({:+.2}%)",
            self.n,
            st.power_sum,
            st.integral,
            rel(st.power_sum, st.integral),
            if self.draw.is_some() { "the pixel's" } else { "first" },
            self.k,
            self.n as f64 / self.k as f64,
            st.irradiance_k,
            st.irradiance_n,
            100.0 * rel(st.irradiance_k, st.irradiance_n)
        ));
        // The map, 2:1, as wide as the panel.
        let w = ui.available_width().max(64.0);
        let (response, painter) = ui.allocate_painter(Vec2::new(w, w * 0.5), Sense::hover());
        let rect = response.rect;
        self.canvas = Some(rect);
        if let Some((_, _, tex)) = &self.texture {
            // World azimuth s shows map column s - rotation / 2 pi.
            let off = (env.map.rotation / TAU) as f32;
            let uv = Rect::from_min_max(Pos2::new(-off, 0.0), Pos2::new(1.0 - off, 1.0));
            painter.image(tex.id(), rect, uv, Color32::WHITE);
        }
        let samples = self.samples();
        let hi = self.highlighted();
        let k = hi.len();
        let mean = samples.iter().map(|x| x.power.element_sum()).sum::<f64>() / samples.len().max(1) as f64;
        let scale = self.n as f64 / self.k.max(1) as f64;
        let radius = |p: DVec3, s: f64| (2.0 * (p.element_sum() * s / mean.max(1e-300)).sqrt()).clamp(1.0, 14.0) as f32;
        let hover = response.hover_pos();
        let mut best: Option<(usize, f32)> = None;
        // The rest as one mesh of small squares (N reaches 65,536), then the first k on top:
        // circles while there are few enough to draw one by one, squares beyond.
        let mut dots = egui::Mesh::default();
        let square = |m: &mut egui::Mesh, q: Pos2, r: f32, c: Color32| {
            m.add_colored_rect(Rect::from_center_size(q, Vec2::splat(2.0 * r)), c);
        };
        let mut first_mesh = egui::Mesh::default();
        let mut circles = Vec::new();
        for (i, x) in samples.iter().enumerate() {
            let (s, t) = world_position(x.dir);
            let q = Pos2::new(rect.left() + s as f32 * rect.width(), rect.top() + t as f32 * rect.height());
            let first = hi.contains(&i);
            let r = if first { radius(x.power, scale).max(4.0) } else { radius(x.power, 1.0).min(1.5) };
            if first {
                let c = x.power / x.power.max_element().max(1e-300);
                let fill = Color32::from_rgb((c.x * 255.0) as u8, (c.y * 255.0) as u8, (c.z * 255.0) as u8);
                if k <= 2048 {
                    circles.push(egui::Shape::circle_filled(q, r, fill));
                    circles.push(egui::Shape::circle_stroke(q, r, Stroke::new(1.5, Color32::BLACK)));
                } else {
                    square(&mut first_mesh, q, r, fill);
                }
            } else {
                square(&mut dots, q, r, Color32::from_rgba_unmultiplied(255, 255, 255, 140));
            }
            if let Some(h) = hover {
                let d = (h - q).length();
                // The first k win ties: they are drawn on top.
                if d <= r.max(4.0) && best.is_none_or(|b| d < b.1 || (first && !hi.contains(&b.0) && d <= b.1 + 1.0)) {
                    best = Some((i, d));
                }
            }
        }
        painter.add(dots);
        painter.add(first_mesh);
        painter.extend(circles);
        let hovered = best.map(|b| b.0);
        if let Some(i) = hovered {
            let x = samples[i];
            let (s, t) = world_position(x.dir);
            let shown = if hi.contains(&i) { x.power * scale } else { x.power };
            let what = if self.draw.is_some() { "the pixel's part" } else { "the first k" };
            response.on_hover_text(format!(
                "sample {i}{}\ndirection ({:.3}, {:.3}, {:.3}), map (s, t) = ({s:.3}, {t:.3})\npower ({:.4}, {:.4}, {:.4})",
                if hi.contains(&i) { format!(" (in {what}, power x {scale:.1})") } else { String::new() },
                x.dir.x,
                x.dir.y,
                x.dir.z,
                shown.x,
                shown.y,
                shown.z
            ));
        }
        self.hovered = hovered;
        out
    }
}
