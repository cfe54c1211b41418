//! The bench report: measurement rows written as CSV, Markdown tables and PNG plots.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use plotters::prelude::*;

/// One measurement. Fields that do not apply stay `None` and are written empty.
#[derive(Clone, Debug, Default)]
pub struct Row {
    pub group: String,
    pub scene: String,
    pub method: String,
    pub setting: String,
    pub threads: Option<usize>,
    pub mrays_per_s: Option<f64>,
    pub build_s: Option<f64>,
    pub memory_bytes: Option<usize>,
    pub primitives: Option<usize>,
    pub max_error: Option<f64>,
    pub rms_error: Option<f64>,
    /// Rays whose hit or miss disagrees with the reference.
    pub mismatches: Option<usize>,
    pub rays: Option<usize>,
    pub avg_newton_steps: Option<f64>,
    pub fallback_share: Option<f64>,
}

const COLUMNS: &[&str] = &[
    "group",
    "scene",
    "method",
    "setting",
    "threads",
    "mrays_per_s",
    "build_s",
    "memory_bytes",
    "primitives",
    "max_error",
    "rms_error",
    "mismatches",
    "rays",
    "avg_newton_steps",
    "fallback_share",
];

fn opt<T: std::fmt::Display>(v: &Option<T>) -> String {
    v.as_ref().map(|x| x.to_string()).unwrap_or_default()
}

fn sig(v: &Option<f64>) -> String {
    v.map(|x| {
        if x == 0.0 {
            "0".into()
        } else if x.abs() >= 0.01 && x.abs() < 1e5 {
            format!("{x:.3}")
        } else {
            format!("{x:.2e}")
        }
    })
    .unwrap_or_default()
}

impl Row {
    fn csv(&self) -> String {
        [
            self.group.clone(),
            self.scene.clone(),
            self.method.clone(),
            self.setting.replace(',', ";"),
            opt(&self.threads),
            opt(&self.mrays_per_s),
            opt(&self.build_s),
            opt(&self.memory_bytes),
            opt(&self.primitives),
            opt(&self.max_error),
            opt(&self.rms_error),
            opt(&self.mismatches),
            opt(&self.rays),
            opt(&self.avg_newton_steps),
            opt(&self.fallback_share),
        ]
        .join(",")
    }
}

/// A report under construction: rows plus Markdown sections.
#[derive(Default)]
pub struct Report {
    pub rows: Vec<Row>,
    pub markdown: String,
}

impl Report {
    pub fn section(&mut self, title: &str, text: &str) {
        let _ = writeln!(self.markdown, "\n## {title}\n\n{text}\n");
    }

    /// A Markdown table of the rows matching `keep`.
    pub fn table(&mut self, keep: impl Fn(&Row) -> bool) {
        let rows: Vec<&Row> = self.rows.iter().filter(|r| keep(r)).collect();
        let mut s = String::from(
            "| scene | method | setting | threads | Mrays/s | build s | memory MB | prims | max err | rms err | mismatches | Newton steps | fallback |\n|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
        );
        for r in rows {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                r.scene,
                r.method,
                r.setting,
                opt(&r.threads),
                sig(&r.mrays_per_s),
                sig(&r.build_s),
                sig(&r.memory_bytes.map(|b| b as f64 / 1e6)),
                opt(&r.primitives),
                sig(&r.max_error),
                sig(&r.rms_error),
                r.mismatches.map(|m| format!("{m}/{}", opt(&r.rays))).unwrap_or_default(),
                sig(&r.avg_newton_steps),
                sig(&r.fallback_share),
            );
        }
        self.markdown.push_str(&s);
        self.markdown.push('\n');
    }

    pub fn write(&self, dir: &Path) -> anyhow::Result<()> {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let mut csv = COLUMNS.join(",");
        csv.push('\n');
        for r in &self.rows {
            csv.push_str(&r.csv());
            csv.push('\n');
        }
        let p = dir.join("results.csv");
        std::fs::write(&p, csv).with_context(|| format!("cannot write {}", p.display()))?;
        let p = dir.join("report.md");
        let md = format!("# Freeform bench report\n{}", self.markdown);
        std::fs::write(&p, md).with_context(|| format!("cannot write {}", p.display()))
    }
}

/// One plotted curve.
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

const FONT: &str = "ubuntu";

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT);
    });
}

/// A log-log plot of `y` against `x`, written as PNG.
pub fn plot(path: &Path, title: &str, x_label: &str, y_label: &str, series: &[Series]) -> anyhow::Result<()> {
    register_font();
    let (w, h) = (1000u32, 650u32);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let pts: Vec<(f64, f64)> =
            series.iter().flat_map(|s| s.points.iter().copied()).filter(|p| p.0 > 0.0 && p.1 > 0.0).collect();
        let (x0, x1) = pts.iter().fold((f64::INFINITY, 0.0f64), |a, p| (a.0.min(p.0), a.1.max(p.0)));
        let (y0, y1) = pts.iter().fold((f64::INFINITY, 0.0f64), |a, p| (a.0.min(p.1), a.1.max(p.1)));
        let (x0, x1) = if x0.is_finite() { (x0 / 3.0, x1 * 3.0) } else { (1e-12, 1.0) };
        let (y0, y1) = if y0.is_finite() { (y0 / 1.5, y1 * 1.5) } else { (0.1, 10.0) };
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT, 24))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| anyhow::anyhow!("plot {}: {e}", path.display()))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style((FONT, 15))
            .x_label_formatter(&|x| format!("{x:.0e}"))
            .draw()
            .map_err(|e| anyhow::anyhow!("plot {}: {e}", path.display()))?;
        for (k, s) in series.iter().enumerate() {
            let color = Palette99::pick(k).to_rgba();
            let mut p: Vec<(f64, f64)> = s.points.iter().copied().filter(|p| p.0 > 0.0 && p.1 > 0.0).collect();
            p.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart
                .draw_series(LineSeries::new(p.clone(), color.stroke_width(2)))
                .map_err(|e| anyhow::anyhow!("plot {}: {e}", path.display()))?
                .label(s.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
            chart
                .draw_series(p.into_iter().map(|q| Circle::new(q, 4, color.filled())))
                .map_err(|e| anyhow::anyhow!("plot {}: {e}", path.display()))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font((FONT, 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| anyhow::anyhow!("plot {}: {e}", path.display()))?;
        root.present().map_err(|e| anyhow::anyhow!("plot {}: {e}", path.display()))?;
    }
    image::save_buffer(path, &buf, w, h, image::ExtendedColorType::Rgb8)
        .with_context(|| format!("cannot write {}", path.display()))
}
