//! View > Continuity check (issue 21, item 2): the G0 / G1 / G2 report of
//! [`renderer::continuity`] on the model on show, run on its own thread (the UI polls it and
//! never waits; a new model or a new gap tolerance cancels it and starts again), its worst
//! edges in a table (a click frames the camera on one) and the failing edges drawn over the
//! viewport, coloured by the tolerance they fail.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::time::Instant;

use egui::Color32;
use glam::DVec3;
use renderer::continuity::{Report, SharedEdge, Tolerances, check_cancellable};
use renderer::math::Aabb;
use renderer::scene::Scene;
use renderer::trace_scene::TraceScene;

use super::{AppCommand, Workbench, viewport};

/// The colours of an edge failing G0 (a gap), G1 (a kink) and G2 (a curvature jump); an edge
/// failing several shows the first.
pub const FAIL_COLOURS: [Color32; 3] =
    [Color32::from_rgb(235, 45, 45), Color32::from_rgb(250, 215, 30), Color32::from_rgb(215, 70, 235)];

/// Rows the table lists at most (worst first).
pub const TABLE_ROWS: usize = 300;

/// Points along each edge drawn.
const LINE_POINTS: usize = 16;

/// A shared edge with the points it is drawn along.
#[derive(Clone, Debug)]
pub struct Row {
    pub edge: SharedEdge,
    pub line: Vec<DVec3>,
}

/// A finished check of one built model.
pub struct Checked {
    /// Every shared edge, worst first for the tolerances as last sorted.
    pub rows: Vec<Row>,
    pub report: Report,
    pub seconds: f64,
    /// The model checked (the result goes stale when another is on show) and the search
    /// radius used.
    trace: Arc<TraceScene>,
    near: f64,
    sorted_for: Option<Tolerances>,
}

struct Run {
    trace: Arc<TraceScene>,
    near: f64,
    started: Instant,
    cancel: Arc<AtomicBool>,
    rx: Receiver<Option<(Report, Vec<Row>, f64)>>,
}

/// The panel's state: tolerances as set, the check running or done, the row picked.
pub struct ContinuityPanel {
    pub open: bool,
    /// The largest gap, in model units (`None`: 1e-5 of the model's diagonal, as `freeform
    /// check`); the search radius for edges lying on each other is ten times it.
    pub g0: Option<f64>,
    /// The largest kink, degrees.
    pub g1: f64,
    /// The largest curvature difference, 1 / model units (`None`: shown, never failed).
    pub g2: Option<f64>,
    /// Failing edges drawn over the viewport.
    pub overlay: bool,
    /// The table row picked last (an index into [`Checked::rows`]).
    pub selected: Option<usize>,
    run: Option<Run>,
    pub result: Option<Checked>,
    /// The diagonal of the patches' bounds of the model on show (the default tolerances'
    /// scale; a scene's ground does not count), and the model it is of.
    pub diagonal: f64,
    diagonal_of: usize,
}

impl Default for ContinuityPanel {
    fn default() -> Self {
        Self {
            open: false,
            g0: None,
            g1: 0.1,
            g2: None,
            overlay: true,
            selected: None,
            run: None,
            result: None,
            diagonal: 1.0,
            diagonal_of: 0,
        }
    }
}

impl ContinuityPanel {
    /// The tolerances as set, for the model last updated with.
    pub fn tolerances(&self) -> Tolerances {
        Tolerances { g0: self.g0.unwrap_or(1e-5 * self.diagonal), g1: self.g1, g2: self.g2 }
    }

    pub fn running(&self) -> bool {
        self.run.is_some()
    }

    /// Seconds the running check has taken so far.
    pub fn running_for(&self) -> Option<f64> {
        self.run.as_ref().map(|r| r.started.elapsed().as_secs_f64())
    }

    /// Whether the result shown is of `trace`.
    pub fn is_current(&self, trace: &Arc<TraceScene>) -> bool {
        self.result.as_ref().is_some_and(|c| Arc::ptr_eq(&c.trace, trace))
    }

    /// Takes a finished run's result; while the panel is open, starts a check of the model on
    /// show if there is none of it at the current gap tolerance (cancelling one of another).
    pub fn update(&mut self, scene: &Arc<Scene>, trace: &Arc<TraceScene>) {
        if let Some(run) = &self.run {
            match run.rx.try_recv() {
                Ok(Some((report, rows, seconds))) => {
                    let (trace, near) = (run.trace.clone(), run.near);
                    self.result = Some(Checked { rows, report, seconds, trace, near, sorted_for: None });
                    self.selected = None;
                    self.run = None;
                }
                Ok(None) | Err(TryRecvError::Disconnected) => self.run = None,
                Err(TryRecvError::Empty) => {}
            }
        }
        if self.diagonal_of != Arc::as_ptr(trace) as usize {
            self.diagonal = renderer::continuity::patch_box(trace).diagonal().max(1e-300);
            self.diagonal_of = Arc::as_ptr(trace) as usize;
        }
        let near = 10.0 * self.tolerances().g0;
        if let Some(run) = &self.run
            && (!self.open || !Arc::ptr_eq(&run.trace, trace) || run.near != near)
        {
            run.cancel.store(true, Ordering::Relaxed);
            self.run = None;
        }
        let done = self.result.as_ref().is_some_and(|c| Arc::ptr_eq(&c.trace, trace) && c.near == near);
        if self.open && !done && self.run.is_none() {
            self.start(scene.clone(), trace.clone(), near);
        }
        let tol = self.tolerances();
        if let Some(c) = &mut self.result
            && c.sorted_for != Some(tol)
        {
            c.rows.sort_by(|x, y| y.edge.severity(&tol).total_cmp(&x.edge.severity(&tol)));
            c.sorted_for = Some(tol);
            self.selected = None;
        }
    }

    fn start(&mut self, scene: Arc<Scene>, trace: Arc<TraceScene>, near: f64) {
        let (tx, rx) = channel();
        let cancel = Arc::new(AtomicBool::new(false));
        let flag = cancel.clone();
        let model = trace.clone();
        let spawned = std::thread::Builder::new().name("continuity-check".into()).spawn(move || {
            let t0 = Instant::now();
            let out = check_cancellable(&scene.geometry, &model.trims, near, &flag).map(|report| {
                let rows = report
                    .edges
                    .iter()
                    .map(|e| Row { edge: *e, line: e.polyline(&scene.geometry, LINE_POINTS) })
                    .collect();
                (report, rows, t0.elapsed().as_secs_f64())
            });
            let _ = tx.send(out);
        });
        if spawned.is_ok() {
            self.run = Some(Run { trace, near, started: Instant::now(), cancel, rx });
        }
    }

    /// Which tolerance colours edge `e` (`None`: it passes).
    pub fn colour(e: &SharedEdge, tol: &Tolerances) -> Option<Color32> {
        e.fails(tol).iter().position(|&f| f).map(|k| FAIL_COLOURS[k])
    }

    /// The failing edges of the current result to draw while the window is open: row index,
    /// points and colour.
    pub fn overlay_lines(&self, trace: &Arc<TraceScene>) -> Vec<(usize, &[DVec3], Color32)> {
        let shown = self.open && self.overlay;
        let Some(c) = self.result.as_ref().filter(|c| shown && Arc::ptr_eq(&c.trace, trace)) else {
            return Vec::new();
        };
        let tol = self.tolerances();
        c.rows
            .iter()
            .enumerate()
            .filter_map(|(k, r)| Self::colour(&r.edge, &tol).map(|col| (k, r.line.as_slice(), col)))
            .collect()
    }
}

/// The box a camera frames to show `line`: a cube three times its largest extent about its
/// centre (an edge is a thin thing; the surfaces either side show around it).
pub fn edge_box(line: &[DVec3]) -> Aabb {
    let b = Aabb::from_points(line.iter().copied());
    if b.is_empty() {
        return b;
    }
    let half = 1.5 * b.extent().max_element().max(1e-9);
    Aabb { min: b.center() - DVec3::splat(half), max: b.center() + DVec3::splat(half) }
}

impl Workbench {
    /// Polls the check and starts one when the panel is open on an unchecked model.
    pub(super) fn poll_continuity(&mut self, ctx: &egui::Context) {
        self.continuity.update(&self.scene, &self.trace);
        if self.continuity.running() {
            ctx.request_repaint_after(std::time::Duration::from_millis(50));
        }
    }

    /// The camera framing row `k`'s edge, looking the way the camera looks now.
    pub fn frame_edge(&self, k: usize) -> Option<renderer::camera::Camera> {
        let row = self.continuity.result.as_ref()?.rows.get(k)?;
        let b = edge_box(&row.line);
        (!b.is_empty()).then(|| viewport::frame_all(&self.camera, &b, self.aspect()))
    }

    /// The Continuity window: tolerances, the state of the check, the worst edges.
    pub(super) fn continuity_window(&mut self, ctx: &egui::Context) -> Vec<AppCommand> {
        let mut out = Vec::new();
        if !self.continuity.open {
            return out;
        }
        let mut open = true;
        let diagonal = self.continuity.diagonal;
        let units = self.doc.units.clone().unwrap_or_else(|| "model units".into());
        // Over the viewport's upper left corner, the model mostly in view beside it.
        let corner = self.viewport_rect.left_top() + egui::vec2(8.0, 8.0);
        let window = egui::Window::new("Continuity").open(&mut open).default_width(560.0);
        let window = if corner.is_finite() { window.default_pos(corner) } else { window };
        window.show(ctx, |ui| {
            let p = &mut self.continuity;
            egui::Grid::new("continuity_tolerances").num_columns(2).show(ui, |ui| {
                ui.label("G0 gap");
                ui.horizontal(|ui| {
                    let mut g0 = p.g0.unwrap_or(1e-5 * diagonal);
                    let speed = g0 * 0.02;
                    let r = ui.add(egui::DragValue::new(&mut g0).speed(speed).range(1e-12..=diagonal.max(1e-12)));
                    if r.changed() && g0 > 0.0 {
                        p.g0 = Some(g0);
                    }
                    ui.label(format!("{units} (edges within {:.3e} are checked)", 10.0 * g0));
                    if p.g0.is_some() && ui.small_button("default").clicked() {
                        p.g0 = None;
                    }
                });
                ui.end_row();
                ui.label("G1 kink");
                ui.add(egui::DragValue::new(&mut p.g1).speed(0.01).range(0.0..=180.0).suffix(" deg"));
                ui.end_row();
                ui.label("G2 curvature");
                ui.horizontal(|ui| {
                    let mut on = p.g2.is_some();
                    ui.checkbox(&mut on, "checked");
                    let mut g2 = p.g2.unwrap_or(10.0 / diagonal.max(1e-300));
                    if on {
                        let speed = g2 * 0.02;
                        ui.add(egui::DragValue::new(&mut g2).speed(speed).range(1e-12..=1e12));
                        ui.label(format!("1/{units}"));
                    }
                    p.g2 = on.then_some(g2);
                });
                ui.end_row();
            });
            ui.horizontal(|ui| {
                ui.checkbox(&mut p.overlay, "draw failing edges:");
                for (name, c) in ["G0", "G1", "G2"].iter().zip(FAIL_COLOURS) {
                    ui.colored_label(c, *name);
                }
            });
            ui.separator();
            let tol = p.tolerances();
            if let Some(s) = p.running_for() {
                ui.horizontal(|ui| {
                    ui.spinner();
                    ui.label(format!("checking {} patches' edges... {s:.1} s", self.trace.patches.len()));
                });
            }
            let Some(c) = p.result.as_ref().filter(|c| Arc::ptr_eq(&c.trace, &self.trace)) else {
                return;
            };
            let r = &c.report;
            let failing = r.failing(&tol);
            ui.label(format!(
                "{} shared edges among {} patch edges ({} collapsed, {} of slivers left out), checked in {:.2} s: {failing} exceed",
                r.edges.len(),
                r.edges_considered,
                r.collapsed,
                r.slivers,
                c.seconds
            ));
            egui::ScrollArea::vertical().max_height(280.0).auto_shrink([false, true]).show(ui, |ui| {
                egui::Grid::new("continuity_edges").striped(true).num_columns(6).show(ui, |ui| {
                    for h in ["edge", "patches", "G0 gap", "G1 deg", "G2", "fails"] {
                        ui.strong(h);
                    }
                    ui.end_row();
                    for (k, row) in c.rows.iter().enumerate().take(TABLE_ROWS) {
                        let e = &row.edge;
                        if ui.selectable_label(p.selected == Some(k), format!("edge {}", k + 1)).clicked() {
                            p.selected = Some(k);
                            out.push(AppCommand::FrameContinuityEdge(k));
                        }
                        ui.label(format!("{} {} / {} {}", e.a.patch, e.a.name(), e.b.patch, e.b.name()));
                        ui.label(format!("{:.3e}", e.g0));
                        ui.label(format!("{:.3}", e.g1));
                        ui.label(format!("{:.3e}", e.g2));
                        let f = e.fails(&tol);
                        ui.horizontal(|ui| {
                            for ((name, fails), col) in ["G0", "G1", "G2"].iter().zip(f).zip(FAIL_COLOURS) {
                                if fails {
                                    ui.colored_label(col, *name);
                                }
                            }
                            if !f.contains(&true) {
                                ui.label("-");
                            }
                        });
                        ui.end_row();
                    }
                });
            });
            if c.rows.len() > TABLE_ROWS {
                ui.label(format!("(the worst {TABLE_ROWS} of {} listed)", c.rows.len()));
            }
        });
        if !open {
            self.continuity.open = false;
        }
        out
    }
}
