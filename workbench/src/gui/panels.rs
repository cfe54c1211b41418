//! The scene panel (parts, placement, variants, cutting planes, lights) and the material panel.
//! They read the document and return the edits made as commands.

use egui::{DragValue, Slider, Ui};
use glam::DVec3;
use renderer::material::bsdf::Bsdf;
use renderer::math::Aabb;
use renderer::scene::{ClipPlane, Light, Material};

use super::command::AppCommand;
use super::doc::Document;
use super::gizmo::Snap;

/// The scene panel. `selected` is the selected part; `bounds` those of the scene on show.
pub fn scene_panel(ui: &mut Ui, doc: &Document, selected: Option<usize>, bounds: &Aabb) -> Vec<AppCommand> {
    let size = if bounds.is_empty() { 1.0 } else { bounds.diagonal().max(1e-9) };
    let mut out = Vec::new();
    ui.heading("Parts");
    let n = doc.parts.len();
    for (k, p) in doc.parts.iter().enumerate() {
        ui.horizontal(|ui| {
            // The box shows and hides; the name selects (outlined in the viewport).
            let mut visible = p.visible;
            let hint = format!("show {}", p.part.name);
            let r = ui.checkbox(&mut visible, "").on_hover_text("shown in the viewport");
            r.widget_info(|| egui::WidgetInfo::selected(egui::Role::CheckBox, true, visible, &hint));
            if r.changed() {
                out.push(AppCommand::SetPartVisible(k, visible));
            }
            let name = ui.selectable_label(selected == Some(k), &p.part.name);
            if name.on_hover_text("select: outlined in the viewport, moved below").clicked() {
                out.push(AppCommand::SelectPart(if selected == Some(k) { None } else { Some(k) }));
            }
            let (np, nt) = (total(&p.part.patches), total(&p.part.triangles));
            let (patches, triangles) = (super::count(np as usize, "patch"), super::count(nt as usize, "triangle"));
            ui.weak(match (np, nt) {
                (_, 0) => patches,
                (0, _) => triangles,
                _ => format!("{patches}, {triangles}"),
            });
        });
    }
    if let Some(k) = selected.filter(|&k| k < n) {
        let p = &doc.parts[k];
        ui.separator();
        ui.label(format!("Move {}", p.part.name));
        // A drag across the panel moves the part about a fifth of the scene; values snap to
        // a thousandth of the scene's size (a power of ten), angles to half degrees.
        let snap = Snap::for_size(size);
        let unit = doc.unit_suffix();
        let (mut translate, mut rotate) = (p.translate, p.rotate);
        let mut moved = false;
        ui.horizontal_wrapped(|ui| {
            ui.label("translate");
            for (axis, v) in ["x", "y", "z"].iter().zip([&mut translate.x, &mut translate.y, &mut translate.z]) {
                let d = DragValue::new(v).speed(size * 5e-4).prefix(format!("{axis} ")).suffix(&unit);
                if ui.add(d.max_decimals(snap.decimals())).changed() {
                    *v = snap.snap_length(*v);
                    moved = true;
                }
            }
        });
        ui.horizontal_wrapped(|ui| {
            ui.label("rotate");
            for (axis, v) in ["x", "y", "z"].iter().zip([&mut rotate.x, &mut rotate.y, &mut rotate.z]) {
                let d = DragValue::new(v).speed(0.25).range(-360.0..=360.0).prefix(format!("{axis} ")).suffix("°");
                if ui.add(d.max_decimals(1)).changed() {
                    *v = snap.snap_angle(*v);
                    moved = true;
                }
            }
        });
        if moved {
            out.push(AppCommand::PlacePart { part: k, rotate, translate });
        }
        let name = |m: Option<u32>| match m {
            None => "(as loaded)".to_owned(),
            Some(i) => doc.materials.get(i as usize).map_or_else(|| format!("{i}"), |m| m.name.clone()),
        };
        let mut m = p.material;
        egui::ComboBox::from_label("material").selected_text(name(m)).show_ui(ui, |ui| {
            ui.selectable_value(&mut m, None, name(None));
            for i in 0..doc.materials.len() as u32 {
                ui.selectable_value(&mut m, Some(i), name(Some(i)));
            }
        });
        if m != p.material {
            out.push(AppCommand::SetPartMaterial(k, m));
        }
        if ui.add_enabled(p.is_moved(), egui::Button::new("Reset placement")).clicked() {
            out.push(AppCommand::PlacePart { part: k, rotate: DVec3::ZERO, translate: DVec3::ZERO });
        }
    }
    ui.separator();
    ui.heading("Variants");
    let names: Vec<String> = doc.base.shading.variants.iter().map(|v| v.name.clone()).collect();
    let current = doc.variant.map_or("(scene materials)".to_owned(), |i| names[i].clone());
    let mut pick = doc.variant;
    egui::ComboBox::from_label("variant").selected_text(current).show_ui(ui, |ui| {
        ui.selectable_value(&mut pick, None, "(scene materials)");
        for (i, n) in names.iter().enumerate() {
            ui.selectable_value(&mut pick, Some(i), n);
        }
    });
    if names.is_empty() {
        ui.weak("the scene defines no [[variant]]");
    }
    if pick != doc.variant {
        out.push(AppCommand::SetVariant(pick));
    }
    ui.separator();
    out.extend(cutting_planes(ui, &doc.clip_planes, bounds, size));
    ui.separator();
    out.extend(lights(ui, &doc.lights));
    out
}

fn total(rs: &[std::ops::Range<u32>]) -> u32 {
    rs.iter().map(|r| r.end.saturating_sub(r.start)).sum()
}

fn cutting_planes(ui: &mut Ui, planes: &[ClipPlane], b: &Aabb, size: f64) -> Option<AppCommand> {
    let mut ch = false;
    let mut planes = planes.to_vec();
    ui.heading("Cutting planes");
    let centre = if b.is_empty() { DVec3::ZERO } else { b.center() };
    let mut remove = None;
    for (i, c) in planes.iter_mut().enumerate() {
        ui.push_id(("clip", i), |ui| {
            let axis = dominant_axis(c.normal);
            ui.label(format!("plane {}: cuts away {axis}", i + 1));
            let mut offset = (c.point - centre).dot(c.normal.normalize_or(DVec3::X));
            if ui.add(Slider::new(&mut offset, -size * 0.5..=size * 0.5).text("offset")).changed() {
                c.point = centre + c.normal.normalize_or(DVec3::X) * offset;
                ch = true;
            }
            ui.horizontal(|ui| {
                if ui.button("Flip").clicked() {
                    c.normal = -c.normal;
                    ch = true;
                }
                if ui.button("Remove").clicked() {
                    remove = Some(i);
                }
            });
        });
    }
    if let Some(i) = remove {
        planes.remove(i);
        ch = true;
    }
    ui.horizontal_wrapped(|ui| {
        for (label, n) in [("Add X plane", DVec3::X), ("Add Y plane", DVec3::Y), ("Add Z plane", DVec3::Z)] {
            if ui.button(label).clicked() {
                planes.push(ClipPlane { point: centre, normal: n });
                ch = true;
            }
        }
    });
    ch.then_some(AppCommand::SetClipPlanes(planes))
}

fn dominant_axis(n: DVec3) -> &'static str {
    let a = n.abs();
    let s = |v: f64| v >= 0.0;
    if a.x >= a.y && a.x >= a.z {
        if s(n.x) { "+x" } else { "-x" }
    } else if a.y >= a.z {
        if s(n.y) { "+y" } else { "-y" }
    } else if s(n.z) {
        "+z"
    } else {
        "-z"
    }
}

fn lights(ui: &mut Ui, lights: &[Light]) -> Vec<AppCommand> {
    let mut out = Vec::new();
    ui.heading("Lights");
    if lights.is_empty() {
        ui.weak("default key and fill lights (the scene names none)");
    }
    for (i, l) in lights.iter().enumerate() {
        let mut l = l.clone();
        ui.push_id(("light", i), |ui| {
            ui.horizontal(|ui| {
                let (kind, v, e) = match &mut l {
                    Light::Directional { towards, intensity } => ("directional, towards", towards, intensity),
                    Light::Point { position, intensity } => ("point at", position, intensity),
                };
                ui.label(format!("{} {kind} ({:.2}, {:.2}, {:.2})", i + 1, v.x, v.y, v.z));
                let mut k = e.max_element();
                let base = if k > 0.0 { *e / k } else { DVec3::ONE };
                if ui.add(DragValue::new(&mut k).speed(0.01).range(0.0..=1e6).prefix("intensity ")).changed() {
                    *e = base * k;
                    out.push(AppCommand::SetLight(i, l));
                }
            });
        });
    }
    out
}

fn color(ui: &mut Ui, label: &str, c: &mut DVec3) -> bool {
    let mut rgb = c.as_vec3().to_array();
    let changed = ui
        .horizontal(|ui| {
            let r = ui.color_edit_button_rgb(&mut rgb);
            ui.label(label);
            r.changed()
        })
        .inner;
    if changed {
        *c = glam::Vec3::from_array(rgb).as_dvec3();
    }
    changed
}

/// The kinds a material can be switched to, with their default parameters (a diffuse
/// colour carried over).
fn kinds(m: &Material) -> [(&'static str, Bsdf); 6] {
    let (has_diffuse, diffuse) = (m.bsdf.has_diffuse(), m.bsdf.diffuse());
    let diffuse = if has_diffuse { diffuse } else { Bsdf::default().diffuse() };
    [
        ("phong", Bsdf::default().map_diffuse(|_| diffuse)),
        ("car paint", Bsdf::CarPaint { base: diffuse, flake: DVec3::splat(0.2), flake_shininess: 60.0, coat_ior: 1.5 }),
        ("glass", Bsdf::Glass { ior: 1.5, tint: DVec3::ONE, thin: false }),
        ("thin glass", Bsdf::Glass { ior: 1.5, tint: DVec3::ONE, thin: true }),
        ("mirror", Bsdf::Mirror { tint: DVec3::splat(0.9) }),
        ("shadow catcher", Bsdf::ShadowCatcher { shadow: 1.0, reflection: 0.0 }),
    ]
}

pub fn kind_name(m: &Material) -> &'static str {
    match m.bsdf {
        Bsdf::Phong { .. } => "phong",
        Bsdf::CarPaint { .. } => "car paint",
        Bsdf::Glass { thin: false, .. } => "glass",
        Bsdf::Glass { thin: true, .. } => "thin glass",
        Bsdf::Mirror { .. } => "mirror",
        Bsdf::Btf { .. } => "BTF",
        Bsdf::ShadowCatcher { .. } => "shadow catcher",
    }
}

/// The material panel: every material with its kind and parameters.
pub fn material_panel(ui: &mut Ui, materials: &[Material]) -> Vec<AppCommand> {
    let mut out = Vec::new();
    ui.heading("Materials");
    for (i, m) in materials.iter().enumerate() {
        let mut m = m.clone();
        let m = &mut m;
        ui.push_id(("material", i), |ui| {
            let mut changed = false;
            egui::CollapsingHeader::new(format!("{} ({})", m.name, kind_name(m))).id_salt(("mat", i)).show(ui, |ui| {
                let mut kind = kind_name(m);
                egui::ComboBox::from_label("kind").selected_text(kind).show_ui(ui, |ui| {
                    for (name, _) in kinds(m) {
                        ui.selectable_value(&mut kind, name, name);
                    }
                });
                if kind != kind_name(m)
                    && let Some((_, s)) = kinds(m).into_iter().find(|(n, _)| *n == kind)
                {
                    m.bsdf = s;
                    changed = true;
                }
                changed |= shader_params(ui, m);
            });
            if changed {
                out.push(AppCommand::SetMaterial(i, m.clone()));
            }
        });
    }
    out
}

fn shader_params(ui: &mut Ui, m: &mut Material) -> bool {
    let mut c = false;
    match &mut m.bsdf {
        Bsdf::Phong { diffuse, specular, shininess } => {
            c |= color(ui, "diffuse", diffuse);
            c |= color(ui, "specular (highlight peak)", specular);
            c |= ui.add(Slider::new(shininess, 0.0..=1000.0).logarithmic(true).text("shininess")).changed();
        }
        Bsdf::CarPaint { base, flake, flake_shininess, coat_ior } => {
            c |= color(ui, "base", base);
            c |= color(ui, "flake", flake);
            c |= ui.add(Slider::new(flake_shininess, 0.0..=1000.0).logarithmic(true).text("flake shininess")).changed();
            c |= ui.add(Slider::new(coat_ior, 1.0..=3.0).text("clear coat index")).changed();
        }
        Bsdf::Glass { ior, tint, .. } => {
            c |= ui.add(Slider::new(ior, 1.0..=3.0).text("index of refraction")).changed();
            c |= color(ui, "tint", tint);
        }
        Bsdf::Mirror { tint } => {
            c |= color(ui, "reflectance", tint);
        }
        Bsdf::ShadowCatcher { shadow, reflection } => {
            ui.label("shows the backdrop behind it, darkened where the objects shadow it");
            c |= ui.add(Slider::new(shadow, 0.0..=1.0).text("shadow")).changed();
            c |= ui.add(Slider::new(reflection, 0.0..=1.0).text("reflection")).changed();
        }
        Bsdf::Btf { btf, mapping } => {
            ui.label(format!("measured material: the scene's BTF {btf} (BTF tab: its sample sphere)"));
            c |= ui.add(DragValue::new(&mut mapping.scale).speed(0.05).range(0.01..=1000.0).prefix("tiles ")).changed();
            let mut deg = mapping.rotation.to_degrees();
            if ui.add(Slider::new(&mut deg, -180.0..=180.0).text("rotation (degrees)")).changed() {
                mapping.rotation = deg.to_radians();
                c = true;
            }
            ui.horizontal(|ui| {
                for s in renderer::material::btf::Scheme::ALL {
                    c |= ui.radio_value(&mut mapping.scheme, s, s.name()).changed();
                }
            });
        }
    }
    c
}
