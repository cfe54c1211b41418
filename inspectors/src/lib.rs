//! Inspector panels of the Freeform workbench: the patch inspector, the trimming-loop view and
//! the light-sample inspector (the BTF sample sphere lives in `btf_sphere`).
//!
//! # Contract with the app
//!
//! Panels never mutate the scene. Each panel is a small state struct the app keeps between
//! frames; its `ui` method draws into an `egui::Ui` from read-only scene data and returns the
//! [`Command`]s the user asked for, which the app applies (re-rendering as needed):
//!
//! ```text
//! // once, when the user clicks the viewport at pixel (x, y) of a width x height film:
//! let ray = camera.frame(width, height).ray(x + 0.5, y + 0.5);
//! let pick = trace.intersect(&ray).map(|hit| Pick::new(&hit, &trace, &scene));
//!
//! // every frame:
//! let mut commands = patch_inspector.ui(ui, pick.as_ref());
//! commands.extend(trim_view.ui(ui, &scene, &trace, pick.as_ref()));
//! if let Some(env) = &scene.environment {
//!     commands.extend(light_view.ui(ui, env));
//! }
//! // over the viewport image, after drawing the film into `viewport_rect`:
//! if let Some(p) = &pick {
//!     p.draw_overlay(&ui.painter_at(viewport_rect), viewport_rect, &camera, &patch_inspector.overlay());
//! }
//! for c in commands { app.apply(c) }
//! ```
//!
//! - [`patch`]: [`patch::Pick`] (everything known about one clicked point: `t`, point,
//!   normal, material and [`patch::Target`]: for a patch its id, its [`renderer::scene::PatchOrigin`]
//!   (file, entity, DE line, name, degree, approximated or split, measured error), the hit's
//!   `(u, v)`, Newton steps, fallback, trim state, its trim surface and `(s, t)`, the loops
//!   enclosing it and the nearest one, the control net and the sub-patch rectangles);
//!   [`patch::Pick::rows`] (the label/value rows the panel shows);
//!   [`patch::PatchInspector`] (the panel; `show_control_net`, `show_subpatches` and
//!   [`patch::PatchInspector::overlay`]); [`patch::Pick::draw_overlay`] (control net,
//!   sub-patch outlines and the hit, projected by [`patch::Projector`], the inverse of
//!   `Camera::frame`, onto a painter over the viewport; the film must fill the rectangle).
//! - [`trim_view`]: [`trim_view::TrimView`] (the panel: a surface's `(s, t)` domain, its loops
//!   with orientation arrows, outer in blue and inner in orange, the kept region as a
//!   constrained Delaunay triangulation, the grid cells, the patches' rectangles, the hit and
//!   live classification under the cursor in [`trim_view::TrimView::hover`]; the wheel zooms,
//!   dragging pans, a click selects the patch there; `surface` is the surface shown and
//!   follows each new pick) and [`trim_mesh::TrimMesh`] (the loops and the triangulation).
//! - [`light_samples`]: [`light_samples::LightSampleView`] (the environment map with its `N`
//!   light samples, the first `k` highlighted, marker size by power; `N`, `k` and rotation
//!   edited through commands; it adopts the environment's `samples` as `k` and its rotation
//!   whenever they change there).
//! - `btf_sphere`: the BTF sample sphere.

pub mod btf_sphere;
pub mod light_samples;
pub mod patch;
pub mod trim_mesh;
pub mod trim_view;

/// What a panel asks the app to do. The app applies these; panels never change the scene.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Select (highlight, inspect) this patch; `None` clears the selection.
    SelectPatch(Option<u32>),
    /// Show this trim surface in the trimming-loop view (and highlight its patches);
    /// `None` clears it.
    SelectSurface(Option<u32>),
    /// Draw the selected patch's control net over the viewport.
    ShowControlNet(bool),
    /// Draw the selected patch's sub-patch outlines (curves on the surface) over the viewport.
    ShowSubPatches(bool),
    /// Environment light samples: the set has `n` samples and the renderer uses its first `k`
    /// per camera sample (each scaled by `n / k`; set `Environment::samples = k`). `1 <= k <= n`.
    SetLightSamples { n: u32, k: u32 },
    /// Environment map rotation about the up axis, radians (`EnvMap::rotation`).
    SetEnvironmentRotation(f64),
    /// Shade the materials of the inspected BTF with this interpolation scheme
    /// (`BtfMapping::scheme`).
    SetBtfScheme(renderer::material::btf::Scheme),
}
