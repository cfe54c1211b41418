//! The BTF sample sphere (paper section 5.2): the 81 measured directions on the hemisphere,
//! projected to a disk (radius proportional to theta, so the rings are evenly spaced), the
//! chosen incident and outgoing directions (drag them), their interpolation neighbours with
//! weights for the selected scheme, the reconstructed value of every scheme beside the ground
//! truth (the micro-geometry rendered at exactly those directions, when the BTF names its
//! source), and the whole texture at the chosen pair of directions. A survey gives each
//! scheme's cost (nanoseconds per look-up on this BTF) and RMS error at random off-sample
//! pairs, and [`Command::SetBtfScheme`] shades the viewport with the chosen one.

use std::f64::consts::{FRAC_PI_2, TAU};
use std::time::Instant;

use egui::{Align2, Color32, FontId, Pos2, Rect, Sense, Stroke, TextureHandle, TextureOptions, Vec2};
use glam::DVec3;
use renderer::material::btf::directions::{DIRECTIONS, angles};
use renderer::material::btf::interpolate::{INTERPOLATOR, Taps, project, taps, taps_dir};
use renderer::material::btf::measure::ground_truth;
use renderer::material::btf::microgeometry::MicroGeometry;
use renderer::material::btf::{Btf, Role, Scheme, random_pairs};

use crate::Command;

const INCIDENT: Color32 = Color32::from_rgb(255, 170, 40);
const OUTGOING: Color32 = Color32::from_rgb(60, 200, 255);

/// The panel's state.
pub struct BtfSphere {
    pub scheme: Scheme,
    /// (theta, phi) in radians.
    pub incident: (f64, f64),
    pub outgoing: (f64, f64),
    /// The texel whose values are shown (click the texture to choose).
    pub texel: (usize, usize),
    /// Display exposure of the texture, stops.
    pub exposure_ev: f32,
    /// The marker being dragged.
    pub dragging: Option<Role>,
    /// Reconstructed values of each scheme and the ground truth, for the last frame.
    pub values: Vec<(Scheme, DVec3)>,
    pub truth: Option<DVec3>,
    /// The disk's screen rectangle in the last frame.
    pub disk: Option<Rect>,
    /// Cost and error of each scheme on the shown BTF (computed once per BTF).
    pub survey: Option<(usize, Vec<SchemeSurvey>)>,
    geometry: Option<(usize, MicroGeometry)>,
    texture: Option<(TextureKey, TextureHandle)>,
}

/// One scheme's cost and error on a BTF.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SchemeSurvey {
    pub scheme: Scheme,
    /// Nanoseconds per look-up (taps of both directions and the decompression), timed here.
    pub ns: f64,
    /// RMS error against the micro-geometry's ground truth at random off-sample pairs, when
    /// the BTF names its source.
    pub rms: Option<f64>,
}

/// Pairs timed, and pairs compared with ground truth, in a survey.
const TIMED: usize = 4000;
const CHECKED: usize = 150;

type TextureKey = (usize, Scheme, [u64; 4], u32);

impl std::fmt::Debug for BtfSphere {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BtfSphere")
            .field("scheme", &self.scheme)
            .field("incident", &self.incident)
            .field("outgoing", &self.outgoing)
            .finish_non_exhaustive()
    }
}

impl Default for BtfSphere {
    fn default() -> Self {
        Self {
            scheme: Scheme::Quadrilinear,
            incident: (40f64.to_radians(), 205f64.to_radians()),
            outgoing: (25f64.to_radians(), 30f64.to_radians()),
            texel: (0, 0),
            exposure_ev: 0.0,
            dragging: None,
            values: Vec::new(),
            truth: None,
            disk: None,
            survey: None,
            geometry: None,
            texture: None,
        }
    }
}

fn to_vector((t, p): (f64, f64)) -> DVec3 {
    DVec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
}

fn srgb(v: f64) -> u8 {
    let v = v.clamp(0.0, 1.0);
    let s = if v <= 0.003_130_8 { 12.92 * v } else { 1.055 * v.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0 + 0.5) as u8
}

impl BtfSphere {
    /// The taps of the selected scheme for the incident and outgoing directions.
    pub fn taps(&self) -> (Taps, Taps) {
        (
            taps(self.scheme, self.incident.0, self.incident.1, Role::Incident),
            taps(self.scheme, self.outgoing.0, self.outgoing.1, Role::Outgoing),
        )
    }

    /// Screen position of a direction on the disk of the last frame.
    pub fn screen_of(&self, (theta, phi): (f64, f64)) -> Option<Pos2> {
        let r = self.disk?;
        let p = project(theta.min(FRAC_PI_2), phi) / FRAC_PI_2;
        Some(r.center() + Vec2::new(p.x as f32, -p.y as f32) * (0.5 * r.width()))
    }

    /// The direction under a screen position (clamped to the hemisphere).
    pub fn direction_at(&self, q: Pos2) -> Option<(f64, f64)> {
        let r = self.disk?;
        let d = (q - r.center()) / (0.5 * r.width());
        let (x, y) = (d.x as f64, -d.y as f64);
        let theta = (x.hypot(y) * FRAC_PI_2).min(89.9f64.to_radians());
        Some((theta, y.atan2(x).rem_euclid(TAU)))
    }

    fn refresh(&mut self, btf: &Btf) {
        let key = btf as *const Btf as usize;
        if self.geometry.as_ref().is_none_or(|g| g.0 != key) {
            self.geometry = btf.source.map(|k| (key, MicroGeometry::new(k, btf.width, btf.height)));
            self.texel = (self.texel.0.min(btf.width - 1), self.texel.1.min(btf.height - 1));
        }
        let t = self.texel.1 * btf.width + self.texel.0;
        self.values = Scheme::ALL
            .iter()
            .map(|&s| {
                let ti = taps(s, self.incident.0, self.incident.1, Role::Incident);
                let to = taps(s, self.outgoing.0, self.outgoing.1, Role::Outgoing);
                (s, btf.lookup(t, &ti, &to))
            })
            .collect();
        self.truth = self.geometry.as_ref().map(|(_, g)| {
            ground_truth(g, self.texel.0, self.texel.1, to_vector(self.incident), to_vector(self.outgoing))
        });
    }

    /// Times every scheme over random pairs and texels, and compares it with the ground truth.
    fn survey(&self, btf: &Btf) -> Vec<SchemeSurvey> {
        let pairs = random_pairs(TIMED, 0x5eed);
        let texel = |k: usize| k * 7919 % btf.texels();
        let truth: Option<Vec<DVec3>> = self.geometry.as_ref().map(|(_, g)| {
            pairs[..CHECKED]
                .iter()
                .enumerate()
                .map(|(k, &(wi, wo))| ground_truth(g, texel(k) % btf.width, texel(k) / btf.width, wi, wo))
                .collect()
        });
        Scheme::ALL
            .iter()
            .map(|&scheme| {
                let look = |k: usize, (wi, wo): (DVec3, DVec3)| {
                    btf.lookup(texel(k), &taps_dir(scheme, wi, Role::Incident), &taps_dir(scheme, wo, Role::Outgoing))
                };
                let t0 = Instant::now();
                let sum: f64 = pairs.iter().enumerate().map(|(k, &p)| look(k, p).x).sum();
                std::hint::black_box(sum);
                let ns = t0.elapsed().as_secs_f64() * 1e9 / TIMED as f64;
                let rms = truth.as_ref().map(|truth| {
                    let e2: f64 =
                        truth.iter().enumerate().map(|(k, t)| (look(k, pairs[k]) - *t).length_squared()).sum();
                    (e2 / (3 * CHECKED) as f64).sqrt()
                });
                SchemeSurvey { scheme, ns, rms }
            })
            .collect()
    }

    fn texture_image(&self, btf: &Btf) -> egui::ColorImage {
        let (ti, to) = self.taps();
        let gain = 2f64.powf(self.exposure_ev as f64);
        let mut px = Vec::with_capacity(btf.texels());
        for t in 0..btf.texels() {
            let v = btf.lookup(t, &ti, &to) * gain;
            px.push(Color32::from_rgb(srgb(v.x), srgb(v.y), srgb(v.z)));
        }
        egui::ColorImage::new([btf.width, btf.height], px)
    }

    pub fn ui(&mut self, ui: &mut egui::Ui, btf: &Btf) -> Vec<Command> {
        ui.heading("BTF sample sphere");
        ui.horizontal(|ui| {
            for s in Scheme::ALL {
                ui.radio_value(&mut self.scheme, s, s.name());
            }
        });
        self.refresh(btf);
        let deg = |a: f64| a.to_degrees();
        ui.label(format!(
            "incident theta {:.1}, phi {:.1}; outgoing theta {:.1}, phi {:.1} (degrees); texel ({}, {}) of {} x {}",
            deg(self.incident.0),
            deg(self.incident.1),
            deg(self.outgoing.0),
            deg(self.outgoing.1),
            self.texel.0,
            self.texel.1,
            btf.width,
            btf.height
        ));
        let w = ui.available_width().clamp(120.0, 420.0);
        let (response, painter) = ui.allocate_painter(Vec2::splat(w), Sense::click_and_drag());
        let rect = response.rect;
        self.disk = Some(rect);
        let c = rect.center();
        let radius = 0.5 * w;
        for ring in 1..=6 {
            let stroke = Stroke::new(1.0, if ring == 6 { Color32::GRAY } else { Color32::DARK_GRAY });
            painter.circle_stroke(c, radius * ring as f32 / 6.0, stroke);
        }
        if self.scheme == Scheme::Barycentric {
            let it = &*INTERPOLATOR;
            for t in &it.triangles {
                for k in 0..3 {
                    let a = angles(t[k]);
                    let b = angles(t[(k + 1) % 3]);
                    if let (Some(p), Some(q)) = (self.screen_of((a.1, a.2)), self.screen_of((b.1, b.2))) {
                        painter.line_segment([p, q], Stroke::new(0.5, Color32::from_gray(70)));
                    }
                }
            }
        }
        for i in 0..DIRECTIONS {
            let (_, t, p) = angles(i);
            if let Some(q) = self.screen_of((t, p)) {
                painter.circle_filled(q, 2.5, Color32::LIGHT_GRAY);
            }
        }
        let (ti, to) = self.taps();
        for (dir, tp, color) in [(self.incident, &ti, INCIDENT), (self.outgoing, &to, OUTGOING)] {
            let Some(q) = self.screen_of(dir) else { continue };
            for (i, wgt) in tp.iter().filter(|t| t.1 != 0.0) {
                let (_, t, p) = angles(i);
                if let Some(s) = self.screen_of((t, p)) {
                    painter.line_segment([q, s], Stroke::new(1.0, color));
                    painter.circle_stroke(s, 5.0, Stroke::new(1.5, color));
                    painter.text(
                        s + Vec2::new(6.0, -6.0),
                        Align2::LEFT_BOTTOM,
                        format!("{wgt:.2}"),
                        FontId::proportional(11.0),
                        color,
                    );
                }
            }
            painter.circle_filled(q, 6.0, color);
        }
        // Dragging: the marker nearest to where the drag starts follows the pointer.
        if let Some(pos) = response.interact_pointer_pos() {
            if response.drag_started() || (response.is_pointer_button_down_on() && self.dragging.is_none()) {
                let d = |dir| self.screen_of(dir).map_or(f32::INFINITY, |q| (q - pos).length());
                self.dragging =
                    Some(if d(self.incident) <= d(self.outgoing) { Role::Incident } else { Role::Outgoing });
            }
            if let (Some(role), Some(dir)) = (self.dragging, self.direction_at(pos)) {
                match role {
                    Role::Incident => self.incident = dir,
                    Role::Outgoing => self.outgoing = dir,
                }
            }
        }
        if !response.is_pointer_button_down_on() && !response.dragged() {
            self.dragging = None;
        }
        let taps_text = |tp: &Taps| {
            tp.iter().filter(|t| t.1 != 0.0).map(|(i, w)| format!("{i}: {w:.3}")).collect::<Vec<_>>().join(", ")
        };
        ui.colored_label(INCIDENT, format!("incident neighbours {}", taps_text(&ti)));
        ui.colored_label(OUTGOING, format!("outgoing neighbours {}", taps_text(&to)));
        egui::Grid::new("btf_values").striped(true).show(ui, |ui| {
            ui.label("scheme");
            ui.label("value (RGB)");
            ui.label("error to ground truth");
            ui.end_row();
            for (s, v) in &self.values {
                ui.label(s.name());
                ui.label(format!("{:.4} {:.4} {:.4}", v.x, v.y, v.z));
                ui.label(self.truth.map_or("-".into(), |t| format!("{:.4}", (*v - t).abs().max_element())));
                ui.end_row();
            }
            ui.label("ground truth");
            ui.label(
                self.truth.map_or("no source micro-geometry".into(), |t| format!("{:.4} {:.4} {:.4}", t.x, t.y, t.z)),
            );
            ui.end_row();
        });
        let mut commands = Vec::new();
        let key = btf as *const Btf as usize;
        if self.survey.as_ref().is_none_or(|s| s.0 != key) {
            self.survey = Some((key, self.survey(btf)));
        }
        if let Some((_, survey)) = &self.survey {
            ui.label(format!(
                "Cost and error of each scheme on this BTF ({TIMED} random look-ups timed here; RMS error at \
                 {CHECKED} random off-sample pairs):"
            ));
            egui::Grid::new("btf_survey").striped(true).show(ui, |ui| {
                ui.label("scheme");
                ui.label("ns / look-up");
                ui.label("RMS error");
                ui.end_row();
                for s in survey {
                    ui.label(s.scheme.name());
                    ui.label(format!("{:.0}", s.ns));
                    ui.label(s.rms.map_or("no source".into(), |e| format!("{e:.2e}")));
                    if ui.button(format!("Shade with {}", s.scheme.name())).clicked() {
                        commands.push(Command::SetBtfScheme(s.scheme));
                    }
                    ui.end_row();
                }
            });
        }
        ui.add(egui::Slider::new(&mut self.exposure_ev, -6.0..=6.0).text("Texture exposure (EV)"));
        let key: TextureKey = (
            key,
            self.scheme,
            [self.incident.0, self.incident.1, self.outgoing.0, self.outgoing.1].map(f64::to_bits),
            self.exposure_ev.to_bits(),
        );
        if self.texture.as_ref().is_none_or(|t| t.0 != key) {
            let tex = ui.ctx().load_texture("btf_pair_texture", self.texture_image(btf), TextureOptions::NEAREST);
            self.texture = Some((key, tex));
        }
        if let Some((_, tex)) = &self.texture {
            let side = w.min(256.0);
            let size = Vec2::new(side, side * btf.height as f32 / btf.width as f32);
            let r = ui.add(egui::Image::new((tex.id(), size)).sense(Sense::click()));
            if let Some(p) = r.interact_pointer_pos().filter(|_| r.clicked()) {
                let f = (p - r.rect.min) / r.rect.size();
                self.texel = (
                    ((f.x * btf.width as f32) as usize).min(btf.width - 1),
                    ((f.y * btf.height as f32) as usize).min(btf.height - 1),
                );
            }
        }
        commands
    }
}
