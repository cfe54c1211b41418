//! The panels in egui_kittest's plain harness: widgets found by label, clicked, dragged and
//! hovered; the returned commands and the panels' state asserted.

use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::{DVec2, DVec3, Vec3};
use inspectors::Command;
use inspectors::light_samples::{LightSampleView, world_position};
use inspectors::patch::{PatchInspector, Pick, Projector};
use inspectors::trim_view::TrimView;
use renderer::camera::Camera;
use renderer::environment::EnvMap;
use renderer::geometry::bezier_patch::BezierPatch;
use renderer::scene::{Environment, PatchOrigin, Scene, ScenePatch};
use renderer::trace_scene::{GeometrySettings, TraceScene};
use renderer::trim::{PatchTrim, TrimLoop, TrimState, TrimSurface};

/// A unit plate at z = 0 (one bicubic patch, slightly domed so that it is not flat) with a
/// circular hole of radius 0.25 at its centre, on a second trim surface's domain; and a
/// second plate with its own trim surface.
fn plate_scene() -> Scene {
    let plate = |x0: f64| {
        let mut cp = [DVec3::ZERO; 16];
        for j in 0..4 {
            for i in 0..4 {
                let z = if (1..3).contains(&i) && (1..3).contains(&j) { 0.05 } else { 0.0 };
                cp[4 * j + i] = DVec3::new(x0 + i as f64 / 3.0, j as f64 / 3.0, z);
            }
        }
        ScenePatch { patch: BezierPatch::new(cp).into(), material: 0 }
    };
    let v = DVec2::new;
    Scene::from(renderer::scene::Geometry {
        patches: vec![plate(0.0), plate(2.0)],
        trim_surfaces: vec![
            TrimSurface { loops: vec![TrimLoop::rect(v(0.0, 0.0), v(1.0, 1.0)), TrimLoop::circle(v(0.5, 0.5), 0.25)] },
            TrimSurface { loops: vec![TrimLoop::circle(v(0.5, 0.5), 0.45)] },
        ],
        patch_trims: vec![
            PatchTrim { patch: 0, surface: 0, s: [0.0, 1.0], t: [0.0, 1.0], angular: [false; 2] },
            PatchTrim { patch: 1, surface: 1, s: [0.0, 1.0], t: [0.0, 1.0], angular: [false; 2] },
        ],
        origins: vec![PatchOrigin {
            patches: 0..1,
            file: "plate.igs".into(),
            entity: 128,
            de_line: 7,
            name: "plate".into(),
            degree: (3, 3),
            rational: false,
            pieces: 1,
            approximated: false,
            max_error: 0.0,
        }],
        ..Default::default()
    })
}

fn camera() -> Camera {
    Camera::look_at(DVec3::new(1.0, 0.3, 4.0), DVec3::new(1.3, 0.5, 0.0), DVec3::Y, 40.0)
}

const W: u32 = 320;
const H: u32 = 240;

/// The pick through pixel `(x, y)` of a `W x H` film.
fn pick_at(trace: &TraceScene, scene: &Scene, x: f64, y: f64) -> Option<Pick> {
    let ray = camera().frame(W, H).ray(x, y);
    trace.intersect(&ray).map(|h| Pick::new(&h, trace, scene))
}

/// The pixel where `p` appears.
fn pixel_of(p: DVec3) -> egui::Pos2 {
    let rect = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(W as f32, H as f32));
    Projector::new(&camera(), rect).and_then(|pr| pr.project(p)).expect("in front of the camera")
}

#[test]
fn pick_reports_patch_origin_hit_and_trim_and_projects_back_to_its_pixel() {
    let scene = plate_scene();
    let trace = TraceScene::build(&scene, &GeometrySettings::default());
    // Aim at a kept point: (0.15, 0.2) is outside the hole.
    let target = pixel_of(DVec3::new(0.15, 0.2, 0.0));
    let pick = pick_at(&trace, &scene, target.x as f64, target.y as f64).expect("hits the plate");
    let p = pick.patch().expect("a patch");
    assert_eq!((p.patch, p.trim, p.surface), (0, TrimState::Kept, Some(0)));
    let o = p.origin.as_ref().expect("origin");
    assert_eq!((o.file.as_str(), o.entity, o.de_line, o.name.as_str()), ("plate.igs", 128, 7, "plate"));
    assert!(p.steps >= 1 && !p.fallback, "{p:?}");
    let st = p.st.expect("st");
    assert!((st - DVec2::new(p.u, p.v)).length() < 1e-12);
    assert!((trace.patches[0].eval(p.u, p.v) - pick.point).length() < 1e-7);
    // The hit projects to the pixel its ray went through.
    let back = pixel_of(pick.point);
    assert!((back - target).length() < 1e-3, "{back:?} vs {target:?}");
    assert!(!p.subpatches.is_empty() && p.outlines.len() == 4 * p.subpatches.len());
    let rows = pick.rows();
    let row = |k: &str| rows.iter().find(|r| r.0 == k).map(|r| r.1.clone()).unwrap_or_default();
    assert_eq!(row("Entity"), "type 128 at DE line 7");
    assert_eq!(row("Trim"), "kept");
    assert_eq!(row("Newton steps"), p.steps.to_string());
    // Inside the outer loop only; nearest is its edge s = 0 about 0.15 away (the hole is
    // about 0.21 away).
    let h = p.loop_hit.as_ref().expect("loops");
    assert_eq!(h.enclosing, [0]);
    let (i, d) = h.nearest.expect("nearest");
    let edge = p.u.min(p.v).min(1.0 - p.u).min(1.0 - p.v);
    assert!(i == 0 && (d - edge).abs() < 1e-12 && (d - 0.15).abs() < 0.01, "{h:?}");
    assert_eq!(row("Enclosing loops"), "0 (outer) of 2");
    assert_eq!(row("Nearest loop"), format!("0 (outer) at {d:.3e}"));
    assert_eq!((row("Conversion").as_str(), row("Pieces").as_str()), ("exact", "1 Bezier -> 1 patch(es)"));
    // The loops on the surface: the nearest (the plate's edge) first, then the hole, whose
    // points lie on the patch at the circle (x = u and y = v on this plate).
    assert_eq!(p.loop_curves.len(), 2);
    assert!(p.loop_curves[0].iter().all(|q| q.x.min(q.y).min(1.0 - q.x).min(1.0 - q.y).abs() < 1e-9));
    let hole = &p.loop_curves[1];
    assert!(hole.len() > 16 && (hole[0] - hole[hole.len() - 1]).length() < 1e-12);
    for q in hole {
        let r = (DVec2::new(q.x, q.y) - DVec2::splat(0.5)).length();
        assert!((r - 0.25).abs() < 1e-4, "{q}");
        assert!((trace.patches[0].eval(q.x, q.y) - *q).length() < 1e-12);
    }
}

#[test]
fn patch_inspector_toggles_overlays_and_selects() {
    let scene = plate_scene();
    let trace = TraceScene::build(&scene, &GeometrySettings::default());
    let target = pixel_of(DVec3::new(0.15, 0.2, 0.0));
    let pick = pick_at(&trace, &scene, target.x as f64, target.y as f64).expect("hit");
    // Tall enough for every row (the curvature rows included).
    let mut harness = Harness::builder().with_size(egui::vec2(800.0, 1200.0)).build_ui_state(
        |ui, (panel, pick, out): &mut (PatchInspector, Pick, Vec<Command>)| {
            let cmds = panel.ui(ui, Some(pick));
            out.extend(cmds);
        },
        (PatchInspector::default(), pick, Vec::new()),
    );
    harness.run();
    harness.get_by_label("Newton steps");
    harness.get_by_label("plate.igs");
    harness.get_by_label("Control net").click();
    harness.run();
    harness.get_by_label("Sub-patch outlines").click();
    harness.run();
    harness.get_by_label("Show trim loops").click();
    harness.run();
    harness.get_by_label("Clear selection").click();
    harness.run();
    let (panel, _, out) = harness.state();
    assert_eq!(
        out,
        &[
            Command::ShowControlNet(false),
            Command::ShowSubPatches(false),
            Command::SelectSurface(Some(0)),
            Command::SelectPatch(None)
        ]
    );
    assert!(!panel.overlay().control_net && !panel.overlay().subpatches);
}

#[test]
fn overlay_draws_net_and_outlines_only_when_asked() {
    let scene = plate_scene();
    let trace = TraceScene::build(&scene, &GeometrySettings::default());
    let q = pixel_of(DVec3::new(0.15, 0.2, 0.0));
    let pick = pick_at(&trace, &scene, q.x as f64, q.y as f64).expect("hit");
    let shapes = |overlay: inspectors::patch::Overlay| {
        let pick = pick.clone();
        let mut h = Harness::builder().with_size(egui::vec2(W as f32, H as f32)).build_ui(move |ui| {
            let rect = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(W as f32, H as f32));
            pick.draw_overlay(&ui.painter_at(rect), rect, &camera(), &overlay);
        });
        h.run();
        h.output().shapes.len()
    };
    let all = inspectors::patch::Overlay::default();
    let none = inspectors::patch::Overlay { control_net: false, subpatches: false, ..all };
    let net = inspectors::patch::Overlay { subpatches: false, ..all };
    let bare = inspectors::patch::Overlay { trim_loops: false, ..none };
    let (n_all, n_none, n_net, n_bare) = (shapes(all), shapes(none), shapes(net), shapes(bare));
    let p = pick.patch().expect("patch");
    assert_eq!(n_none - n_bare, p.loop_curves.len());
    // The hit marker (and the loops); plus 8 net lines and 16 control points; plus the outlines.
    assert_eq!(n_net - n_none, 8 + 16);
    assert_eq!(n_all - n_net, p.outlines.len());
}

#[test]
fn trim_view_follows_the_pick_classifies_under_the_cursor_and_selects() {
    let scene = plate_scene();
    let trace = TraceScene::build(&scene, &GeometrySettings::default());
    // A hit of the second plate (surface 1), then of the first.
    let q = pixel_of(DVec3::new(2.3, 0.5, 0.0));
    let pick1 = pick_at(&trace, &scene, q.x as f64, q.y as f64);
    assert_eq!(pick1.as_ref().and_then(|p| p.patch()).map(|p| (p.patch, p.surface)), Some((1, Some(1))));
    type State = (TrimView, Scene, TraceScene, Option<Pick>, Vec<Command>);
    let mut harness = Harness::builder().with_size(egui::vec2(700.0, 600.0)).build_ui_state(
        |ui, (view, scene, trace, pick, out): &mut State| {
            let cmds = view.ui(ui, scene, trace, pick.as_ref());
            out.extend(cmds);
        },
        (TrimView::default(), scene, trace, None, Vec::new()),
    );
    harness.run();
    // No pick yet: the first surface.
    assert_eq!(harness.state().0.surface, Some(0));
    // Hover the hole and the kept frame.
    let at = |h: &Harness<State>, s: f64, t: f64| h.state().0.screen_of(DVec2::new(s, t)).expect("canvas");
    let q = at(&harness, 0.5, 0.55);
    harness.hover_at(q);
    harness.run();
    let hv = harness.state().0.hover.expect("hover");
    assert!(!hv.inside && (hv.st - DVec2::new(0.5, 0.55)).length() < 0.01, "{hv:?}");
    let (i, d) = hv.nearest_loop.expect("nearest loop");
    assert!(i == 1 && (d - 0.2).abs() < 0.01, "{hv:?}");
    let q = at(&harness, 0.1, 0.9);
    harness.hover_at(q);
    harness.run();
    let hv = harness.state().0.hover.expect("hover");
    assert!(hv.inside && hv.cell.is_some(), "{hv:?}");
    // The mesh is there and has the right area (1 - hole).
    let area = harness.state().0.mesh().expect("mesh").area();
    assert!((area - (1.0 - std::f64::consts::PI * 0.0625)).abs() < 2e-3, "{area}");
    // Clicking the domain selects the patch there.
    let q = at(&harness, 0.1, 0.9);
    harness.drag_at(q);
    harness.drop_at(q);
    harness.run();
    assert_eq!(harness.state().4.last(), Some(&Command::SelectPatch(Some(0))));
    // A pick on surface 1's plate: the view follows it.
    harness.state_mut().3 = pick1.clone();
    harness.run();
    let follows = pick1.as_ref().and_then(|p| p.patch()).and_then(|p| p.surface);
    assert_eq!(harness.state().0.surface, follows);
    // Stepping the surface number asks the app to select it.
    harness.state_mut().4.clear();
    let spin = harness.get_by_role(Role::SpinButton);
    spin.set_value_accesskit(1.0);
    harness.run();
    assert_eq!(harness.state().0.surface, Some(1));
    // Dragging pans the view: the same (s, t) moves on screen.
    let before = at(&harness, 0.5, 0.5);
    harness.drag_at(before);
    harness.hover_at(before + egui::vec2(40.0, 25.0));
    harness.drop_at(before + egui::vec2(40.0, 25.0));
    harness.run();
    let after = at(&harness, 0.5, 0.5);
    assert!((after - before - egui::vec2(40.0, 25.0)).length() < 2.0, "{before:?} -> {after:?}");
}

/// A map with a bright warm sun on a blue sky and a dark ground.
fn sky() -> Environment {
    let (w, h) = (128u32, 64u32);
    let mut t = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let (dx, dy) = (x as f32 - 40.0, y as f32 - 20.0);
            t.push(if dx * dx + dy * dy < 16.0 {
                Vec3::new(50.0, 40.0, 20.0)
            } else if y < h / 2 {
                Vec3::new(0.3, 0.4, 0.9)
            } else {
                Vec3::splat(0.05)
            });
        }
    }
    Environment::new(EnvMap::new(w, h, t).expect("map"), 8)
}

#[test]
fn light_sample_view_edits_k_n_and_rotation_and_markers_follow() {
    type State = (LightSampleView, Environment, Vec<Command>);
    let mut harness = Harness::builder().with_size(egui::vec2(800.0, 700.0)).build_ui_state(
        |ui, (view, env, out): &mut State| {
            let cmds = view.ui(ui, env);
            out.extend(cmds);
        },
        (LightSampleView::new(256), sky(), Vec::new()),
    );
    harness.run();
    // k follows the environment's samples; the powers integrate the map.
    let (view, ..) = harness.state();
    assert_eq!((view.n, view.k, view.samples().len()), (256, 8, 256));
    let st = view.stats;
    assert!((st.power_sum - st.integral).abs() < 1e-6 * st.integral, "{st:?}");
    harness.get_by_label("Double k").click();
    harness.run();
    harness.get_by_label("Halve N").click();
    harness.run();
    assert_eq!(
        harness.state().2,
        [Command::SetLightSamples { n: 256, k: 16 }, Command::SetLightSamples { n: 128, k: 16 }]
    );
    // The app applies k; the view keeps it.
    harness.state_mut().1.samples = 16;
    harness.run();
    assert_eq!((harness.state().0.n, harness.state().0.k), (128, 16));
    // Hovering a marker finds its sample.
    let q = harness.state().0.marker_position(0).expect("marker");
    harness.hover_at(q);
    harness.run();
    let hovered = harness.state().0.hovered.expect("a sample under the cursor");
    let d = harness.state().0.samples()[hovered].dir;
    let d0 = harness.state().0.samples()[0].dir;
    assert!(hovered == 0 || (d - d0).length() < 0.1);
    // Rotation: the slider asks for it; once applied the markers move by it in azimuth.
    harness.state_mut().2.clear();
    harness.get_by_role_and_label(Role::Slider, "Rotation (degrees)").set_value_accesskit(90.0);
    harness.run();
    let rot = match harness.state().2.last() {
        Some(Command::SetEnvironmentRotation(r)) => *r,
        c => panic!("{c:?}"),
    };
    assert!((rot - std::f64::consts::FRAC_PI_2).abs() < 1e-9, "{rot}");
    // A sample away from the poles (sample 0 sits at the zenith, where azimuth is undefined).
    let i = harness.state().0.samples().iter().position(|x| x.dir.y.abs() < 0.9).expect("a sample off the poles");
    let s_before = world_position(harness.state().0.samples()[i].dir).0;
    let mut env = harness.state().1.clone();
    let mut map = (*env.map).clone();
    map.rotation = rot;
    env.map = std::sync::Arc::new(map);
    harness.state_mut().1 = env;
    harness.run();
    let s_after = world_position(harness.state().0.samples()[i].dir).0;
    let shift = (s_after - s_before).rem_euclid(1.0);
    assert!((shift - 0.25).abs() < 1e-9, "{s_before} -> {s_after}");
    assert!((harness.state().0.rotation_degrees - 90.0).abs() < 1e-9);
    // The whole turn: 260 degrees is asked for as 260 (the slider once stopped at 180), and a
    // map turned by -100 degrees shows as 260.
    harness.get_by_role_and_label(Role::Slider, "Rotation (degrees)").set_value_accesskit(260.0);
    harness.run();
    assert!(
        matches!(harness.state().2.last(), Some(Command::SetEnvironmentRotation(r)) if (r.to_degrees() - 260.0).abs() < 1e-9)
    );
    let mut env = harness.state().1.clone();
    let mut map = (*env.map).clone();
    map.rotation = (-100f64).to_radians();
    env.map = std::sync::Arc::new(map);
    harness.state_mut().1 = env;
    harness.run();
    assert!((harness.state().0.rotation_degrees - 260.0).abs() < 1e-9, "{}", harness.state().0.rotation_degrees);
}

#[test]
fn light_sample_view_shows_the_set_the_renderer_lights_a_pixel_with() {
    // With interleaving over 3x3 blocks the view shows the 9 k directions of a block's set
    // for one camera sample, the pixel's own k highlighted; the 9 pixels' parts are disjoint
    // and cover the set; and a white floor's environment light at that pixel is exactly the
    // highlighted samples' (times 9), as the renderer computes it.
    type State = (LightSampleView, Environment);
    let mut view = LightSampleView::new(256);
    view.block = 3;
    view.draw = Some(inspectors::light_samples::Draw { x: 7, y: 4, sample: 2, block: 3 });
    let mut harness = Harness::builder()
        .with_size(egui::vec2(800.0, 700.0))
        .build_ui_state(|ui, (view, env): &mut State| drop(view.ui(ui, env)), (view, sky()));
    harness.run();
    let (view, env) = harness.state();
    let k = env.samples as usize;
    assert_eq!((view.k as usize, view.n as usize, view.samples().len()), (k, 9 * k, 9 * k));
    // Pixel (7, 4) is part 7 % 3 + 3 (4 % 3) = 4 of its block.
    assert_eq!(view.highlighted(), 4 * k..5 * k);
    let mut covered = vec![0; 9 * k];
    for (x, y) in (6..9).flat_map(|x| (3..6).map(move |y| (x, y))) {
        let pick = renderer::interleave::light_pick(x, y, 2, 3);
        for i in pick.part(k) {
            covered[i] += 1;
        }
        // Same block, same sample: the same directions.
        assert_eq!(pick.samples(env, 0..9 * k)[0].dir, view.samples()[0].dir);
    }
    assert!(covered.iter().all(|&c| c == 1), "{covered:?}");
    // Not the canonical set: it is scrambled for this block and sample.
    let canonical = env.distribution.samples(&env.map, 9 * k, 0, 9 * k, 0);
    assert!(canonical.iter().zip(view.samples()).all(|(a, b)| a.dir != b.dir));
    // What the renderer computes at the pixel: a white Lambertian floor, nothing above it.
    let white =
        renderer::scene::Material { bsdf: renderer::material::bsdf::Bsdf::lambert(DVec3::ONE), ..Default::default() };
    let mut scene = Scene {
        shading: renderer::scene::Shading { materials: vec![white], ..Default::default() },
        ..Default::default()
    };
    scene.geometry_mut().triangles.extend(import::shapes::square(DVec3::ZERO, DVec3::Y, 100.0, 0));
    scene.shading.environment = Some(env.clone());
    let ts = TraceScene::build(&scene, &GeometrySettings::default());
    let cam = Camera::look_at(DVec3::new(0.0, 2.0, 0.0), DVec3::ZERO, DVec3::Z, 40.0);
    let f = renderer::render::FrameSetup::new(&scene, &cam, 16, 16, 4);
    let mut split = renderer::shade::Split::default();
    let ray = renderer::render::sample_ray(&f, 7, 4, 2);
    let pick = renderer::interleave::light_pick(7, 4, 2, 3);
    renderer::shade::radiance_split(&ts, &scene, &f.lights, &ray, pick, &mut split);
    let expected: DVec3 = view.samples()[view.highlighted()]
        .iter()
        .map(|s| s.power * 9.0 * (s.dir.y.max(0.0) / std::f64::consts::PI))
        .sum();
    assert!((split.light - expected).length() < 1e-9 * expected.length(), "{} vs {expected}", split.light);
}

/// The impeller's trim loops drawn on the surface follow it: consecutive points of every
/// polyline are close on the model (a straight (s, t) segment drawn as one 3D chord cut across
/// the hub on trim surfaces 67 and 32).
#[test]
fn trim_loops_on_the_surface_follow_the_impeller() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/iges/impeller.igs");
    let scene = import::load(&path).expect("the impeller loads").scene;
    let trace = TraceScene::build(&scene, &GeometrySettings::default());
    let diag = trace.bounds.diagonal();
    let mut checked = 0;
    for surface in [67u32, 32] {
        let patch = (0..scene.patches.len()).find(|&p| trace.trims.patch(p).is_some_and(|m| m.grid == surface));
        let Some(patch) = patch else { panic!("no patch on trim surface {surface}") };
        // A ray onto the patch from outside along its normal, at the first (u, v) it hits.
        let hit = (1..8).flat_map(|i| (1..8).map(move |j| (i as f64 / 8.0, j as f64 / 8.0))).find_map(|(u, v)| {
            let p = &trace.patches[patch];
            let n = p.normal(u, v)?;
            let at = p.eval(u, v);
            [n, -n].into_iter().find_map(|n| {
                let ray = renderer::math::Ray::new(at + n * diag, -n);
                trace.intersect(&ray).filter(
                    |h| matches!(h.kind, renderer::trace_scene::HitKind::Patch { patch: q, .. } if q as usize == patch),
                )
            })
        });
        let Some(hit) = hit else { continue };
        let pick = Pick::new(&hit, &trace, &scene);
        let curves = &pick.patch().expect("a patch pick").loop_curves;
        assert!(!curves.is_empty(), "surface {surface}: no loop drawn");
        for line in curves {
            let longest = line.windows(2).map(|w| (w[1] - w[0]).length()).fold(0.0, f64::max);
            assert!(
                longest < 0.02 * diag,
                "surface {surface}: a chord of {longest} ({} of the diagonal)",
                longest / diag
            );
        }
        checked += 1;
    }
    assert!(checked > 0, "no pick on the impeller's trim surfaces 67 and 32");
}
