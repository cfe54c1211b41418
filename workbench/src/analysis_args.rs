//! `freeform render --analysis MODE` and its settings: the surface-analysis modes of
//! [`renderer::analysis`] from the command line, and the curvature legend drawn into the image.

use anyhow::bail;
use glam::{DVec3, Vec3};
use renderer::analysis::{Analysis, CurvatureKind, CurvatureMap, ramp};
use renderer::film::Film;

/// The analysis options of `freeform render`.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct AnalysisArgs {
    /// Render a surface analysis instead of the lit image: zebra, curvature, isoparms, draft
    /// or highlight (exact derivatives at each hit; no lights, so --spp 4 is plenty).
    #[arg(long, value_name = "MODE")]
    pub analysis: Option<String>,
    /// curvature: gaussian, mean (default), min or max (principal).
    #[arg(long, value_name = "KIND")]
    pub curvature: Option<String>,
    /// curvature: the colour scale's range `LO,HI` (default: from the visible surfaces,
    /// symmetric about zero).
    #[arg(long, value_name = "LO,HI", allow_hyphen_values = true)]
    pub range: Option<String>,
    /// curvature: a logarithmic scale (three decades of magnitude).
    #[arg(long)]
    pub log: bool,
    /// zebra: light bars around the full turn (default 16); highlight: light lines seen by
    /// normals within 45 degrees of the light plane's normal (default 16).
    #[arg(long, value_name = "N")]
    pub stripes: Option<u32>,
    /// zebra, highlight: the lit fraction of each period, 0 to 1 (default 0.5).
    #[arg(long, value_name = "F")]
    pub stripe_width: Option<f64>,
    /// zebra: the bars' angle in the view, degrees from up towards right (default 0).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub stripe_angle: Option<f64>,
    /// zebra: bars fixed in the world along `X,Y,Z` instead of following the camera;
    /// highlight: the light lines' direction (default: the model box's longest axis across
    /// the light plane's normal).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub stripe_direction: Option<String>,
    /// isoparms: lines inside each patch per direction (default 1).
    #[arg(long, value_name = "N")]
    pub isoparms: Option<u32>,
    /// draft: the pull direction `X,Y,Z` (default 0,1,0) and the least draft angle in degrees
    /// (default 3).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub pull: Option<String>,
    #[arg(long, value_name = "DEG")]
    pub draft_angle: Option<f64>,
    /// highlight: the normal `X,Y,Z` of the plane the light lines lie in, a diagonal of the
    /// model beyond its centre (default: the model box's thinnest axis, a panel's normal or
    /// a car's up).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub light_plane: Option<String>,
}

fn numbers<const N: usize>(s: &str, what: &str) -> anyhow::Result<[f64; N]> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| anyhow::anyhow!("{what} `{s}`: expected {N} numbers separated by commas"))?;
    match <[f64; N]>::try_from(v) {
        Ok(a) if a.iter().all(|x| x.is_finite()) => Ok(a),
        _ => bail!("{what} `{s}`: expected {N} finite numbers separated by commas"),
    }
}

fn direction(s: &str, what: &str) -> anyhow::Result<DVec3> {
    let d = DVec3::from_array(numbers::<3>(s, what)?);
    if d.length() == 0.0 {
        bail!("{what} `{s}` must not be zero");
    }
    Ok(d.normalize())
}

impl AnalysisArgs {
    /// The analysis asked for, if any (not yet resolved for the view).
    pub fn analysis(&self) -> anyhow::Result<Option<Analysis>> {
        let Some(name) = &self.analysis else {
            if self.curvature.is_some() || self.range.is_some() || self.log {
                bail!("--curvature, --range and --log need --analysis curvature");
            }
            return Ok(None);
        };
        let Some(mut a) = Analysis::named(name) else {
            bail!("unknown analysis `{name}`; the modes are {}", Analysis::NAMES.join(", "));
        };
        let stripes = |count: &mut u32, width: &mut f64| -> anyhow::Result<()> {
            if let Some(n) = self.stripes {
                if n == 0 || n > 10_000 {
                    bail!("--stripes must be 1 to 10000");
                }
                *count = n;
            }
            if let Some(w) = self.stripe_width {
                if !(w > 0.0 && w < 1.0) {
                    bail!("--stripe-width must be between 0 and 1");
                }
                *width = w;
            }
            Ok(())
        };
        if self.light_plane.is_some() && !matches!(a, Analysis::Highlight(_)) {
            bail!("--light-plane needs --analysis highlight");
        }
        match &mut a {
            Analysis::Highlight(l) => {
                stripes(&mut l.count, &mut l.width)?;
                if let Some(d) = &self.stripe_direction {
                    l.direction = direction(d, "--stripe-direction")?;
                }
                if let Some(d) = &self.light_plane {
                    l.plane_normal = direction(d, "--light-plane")?;
                }
                if l.direction != DVec3::ZERO
                    && l.plane_normal != DVec3::ZERO
                    && l.direction.cross(l.plane_normal).length() < 1e-6
                {
                    bail!("the light lines' direction (--stripe-direction) must not be the light plane's normal");
                }
            }
            Analysis::Zebra(z) => {
                stripes(&mut z.count, &mut z.width)?;
                if let Some(t) = self.stripe_angle {
                    if !t.is_finite() {
                        bail!("--stripe-angle must be finite");
                    }
                    z.angle = t;
                }
                if let Some(d) = &self.stripe_direction {
                    z.direction = direction(d, "--stripe-direction")?;
                    z.follow_camera = false;
                }
            }
            Analysis::Curvature(c) => {
                if let Some(k) = &self.curvature {
                    c.kind = CurvatureKind::ALL
                        .into_iter()
                        .find(|x| x.name() == k)
                        .ok_or_else(|| anyhow::anyhow!("unknown curvature `{k}`; use gaussian, mean, min or max"))?;
                }
                if let Some(r) = &self.range {
                    let [lo, hi] = numbers::<2>(r, "--range")?;
                    if !(hi > lo) {
                        bail!("--range `{r}`: the high end must exceed the low end");
                    }
                    (c.range, c.auto) = ([lo, hi], false);
                }
                c.log = self.log;
            }
            Analysis::Isoparms(i) => {
                if let Some(n) = self.isoparms {
                    if n > 1000 {
                        bail!("--isoparms must be 0 to 1000");
                    }
                    i.lines = n;
                }
            }
            Analysis::Draft(d) => {
                if let Some(p) = &self.pull {
                    d.pull = direction(p, "--pull")?;
                }
                if let Some(t) = self.draft_angle {
                    if !(0.0..90.0).contains(&t) {
                        bail!("--draft-angle must be 0 to 90 degrees");
                    }
                    d.min_angle = t;
                }
            }
        }
        Ok(Some(a))
    }
}

/// Where the legend's ticks sit on the colour scale (1 at the top: the range's high end).
pub const LEGEND_TICKS: [f64; 5] = [1.0, 0.75, 0.5, 0.25, 0.0];

/// The legend's title: which curvature, its unit, and the scale.
pub fn legend_title(c: &CurvatureMap) -> String {
    format!("{} curvature ({}{})", c.kind.name(), c.kind.unit(), if c.log { ", log scale" } else { "" })
}

/// The value at each of [`LEGEND_TICKS`], top to bottom.
pub fn legend_values(c: &CurvatureMap) -> [String; 5] {
    LEGEND_TICKS.map(|t| format!("{:.4e}", c.value_at(t)))
}

/// The curvature scale's legend: a colour bar along the image's right edge (top: the
/// range's high end), ticks at each quarter; and its values, top to bottom, as text.
pub fn draw_legend(film: &mut Film, a: &Analysis) -> Option<String> {
    let c = a.legend()?;
    let (w, h) = (film.width as usize, film.height as usize);
    let bw = (w / 40).clamp(4, 24);
    let (top, bottom) = (h / 10, h - h / 10);
    let x0 = w.saturating_sub(bw + w / 50 + 2);
    if bottom <= top + 4 || x0 == 0 {
        return None;
    }
    let span = (bottom - top - 1) as f64;
    for y in top..bottom {
        let t = 1.0 - (y - top) as f64 / span;
        let tick = LEGEND_TICKS.iter().any(|q| ((t - q) * span).abs() < 0.5);
        for x in x0.saturating_sub(1)..(x0 + bw + 1).min(w) {
            let edge = x < x0 || x >= x0 + bw || tick;
            film.pixels[y * w + x] = if edge { Vec3::ZERO } else { ramp(t).as_vec3() };
        }
    }
    Some(format!("{}, bar top to bottom: {}", legend_title(c), legend_values(c).join(", ")))
}
