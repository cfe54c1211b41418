//! The `btf` group: look-ups per second per core for each interpolation scheme beside its
//! RMS error to ground truth at random off-sample direction pairs (the micro-geometry
//! rendered at exactly those directions); compression ratio against error over a sweep of
//! clusters and components; and the cost of BTF shading in a rendered frame.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use rayon::prelude::*;
use renderer::glam::DVec3;
use renderer::material::bsdf::Bsdf;
use renderer::material::btf::interpolate::taps_dir;
use renderer::material::btf::measure::{RawBtf, TEXEL_LEN, ground_truth};
use renderer::material::btf::microgeometry::MicroGeometry;
use renderer::material::btf::surface::BtfMapping;
use renderer::material::btf::{Btf, CompressSettings, MaterialKind, Role, Scheme, compress, random_pairs};
use renderer::render::{RenderSettings, render};
use renderer::sampling::mix64;
use renderer::scene::{Environment, Light, Material};
use renderer::trace_scene::{GeometrySettings, TraceScene};

use super::report::{Report, Row, Series, plot};
use super::scenes;

fn unit(k: u64) -> f64 {
    (mix64(k) >> 11) as f64 / (1u64 << 53) as f64
}

#[derive(Clone, Copy)]
struct Query {
    texel: usize,
    /// A texture position in the texel, and a uniform number for the stochastic filter.
    s: f64,
    t: f64,
    u: f64,
    wi: DVec3,
    wo: DVec3,
}

fn queries(btf: &Btf, n: usize, seed: u64) -> Vec<Query> {
    random_pairs(n, seed)
        .into_iter()
        .zip(0u64..)
        .map(|((wi, wo), k)| {
            let texel = (mix64(seed ^ k.wrapping_mul(0x51)) % btf.texels() as u64) as usize;
            let (x, y) = ((texel % btf.width) as f64, (texel / btf.width) as f64);
            Query {
                texel,
                s: (x + unit(seed ^ (k * 5 + 3))) / btf.width as f64,
                t: (y + unit(seed ^ (k * 5 + 4))) / btf.height as f64,
                u: unit(seed ^ (k * 5 + 5)),
                wi,
                wo,
            }
        })
        .collect()
}

/// Millions of look-ups per second on one thread (taps of both directions and the
/// decompression), repeated for at least `seconds`. With `per_hit > 1`, as the renderer
/// shades: the first of each `per_hit` queries gives a hit, its texel (stochastic bilinear
/// filtering at a random texture position) and its outgoing taps, which the light samples
/// (the incident directions of all `per_hit` queries) share.
fn lookups_per_second(btf: &Btf, scheme: Scheme, q: &[Query], seconds: f64, per_hit: usize) -> f64 {
    rate(seconds, q.len(), || {
        q.chunks(per_hit)
            .map(|c| {
                let to = taps_dir(scheme, c[0].wo, Role::Outgoing);
                let texel = if per_hit == 1 { c[0].texel } else { btf.texel_stochastic(c[0].s, c[0].t, c[0].u) };
                c.iter().map(|x| btf.lookup(texel, &taps_dir(scheme, x.wi, Role::Incident), &to).x).sum::<f64>()
            })
            .sum::<f64>()
    })
}

/// Light samples per hit in the shading patterns.
const LIGHTS: usize = 17;
/// Pixels per side of the frame-like tile.
const TILE: usize = 64;

/// Look-ups as a rendered tile makes them: a `TILE x TILE` pixel tile on a flat surface
/// seen from an eye 1.7 tile widths away, one texel per pixel (the texture tiled), the view
/// direction per pixel, and `LIGHTS` light directions fixed in the world (one pass's
/// environment samples), so neighbouring pixels share what a frame shares.
fn tile_lookups_per_second(btf: &Btf, scheme: Scheme, seconds: f64) -> f64 {
    let lights: Vec<DVec3> = random_pairs(LIGHTS, 0x11).into_iter().map(|p| p.0).collect();
    let eye = DVec3::new(0.3, -0.8, 1.5);
    rate(seconds, TILE * TILE * LIGHTS, || {
        let mut sum = 0.0;
        for y in 0..TILE {
            for x in 0..TILE {
                let p = DVec3::new(x as f64, y as f64, 0.0) / TILE as f64;
                let to = taps_dir(scheme, (eye - p).normalize(), Role::Outgoing);
                let texel = (y % btf.height) * btf.width + x % btf.width;
                sum +=
                    lights.iter().map(|&l| btf.lookup(texel, &taps_dir(scheme, l, Role::Incident), &to).x).sum::<f64>();
            }
        }
        sum
    })
}

/// Millions of `count` look-ups a `pass` makes per second on this thread, for at least
/// `seconds` (time on the core where the scheduler tells it).
fn rate(seconds: f64, count: usize, pass: impl Fn() -> f64) -> f64 {
    std::hint::black_box(pass());
    let t0 = Instant::now();
    let c0 = cpu_seconds();
    let mut n = 0usize;
    while n == 0 || t0.elapsed().as_secs_f64() < seconds {
        std::hint::black_box(pass());
        n += 1;
    }
    let secs = match (c0, cpu_seconds()) {
        (Some(a), Some(b)) if b > a => b - a,
        _ => t0.elapsed().as_secs_f64(),
    };
    (n * count) as f64 / secs / 1e6
}

/// This thread's time on a core (Linux `/proc/thread-self/schedstat`, nanoseconds), so that
/// a rate per core does not count the time other processes hold the core.
fn cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    Some(s.split_whitespace().next()?.parse::<f64>().ok()? * 1e-9)
}

/// RMS and max error (over RGB values) of `f` against the ground truth.
fn errors(truth: &[DVec3], q: &[Query], f: impl Fn(&Query) -> DVec3 + Sync) -> (f64, f64) {
    let d: Vec<DVec3> = q.par_iter().zip(truth).map(|(x, t)| f(x) - *t).collect();
    let sum2: f64 = d.iter().map(|v| v.length_squared()).sum();
    let max = d.iter().map(|v| v.abs().max_element()).fold(0.0, f64::max);
    ((sum2 / (3 * d.len().max(1)) as f64).sqrt(), max)
}

fn data(p: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data").join(p)
}

pub fn run(rep: &mut Report, out: &Path, quick: bool) -> anyhow::Result<()> {
    let size = if quick { 8 } else { 32 };
    let kind = MaterialKind::Leather;
    let geo = MicroGeometry::new(kind, size, size);
    let t0 = Instant::now();
    let raw = RawBtf::measure(&geo);
    let measure_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let btf = compress(&raw, &CompressSettings::default(), Some(kind));
    let compress_s = t1.elapsed().as_secs_f64();

    // 1. Schemes: speed per core against error at random off-sample pairs.
    let n = if quick { 300 } else { 3000 };
    let q = queries(&btf, n, 0xb7f);
    let truth: Vec<DVec3> =
        q.par_iter().map(|x| ground_truth(&geo, x.texel % size, x.texel / size, x.wi, x.wo)).collect();
    let rms_truth = (truth.iter().map(|t| t.length_squared()).sum::<f64>() / (3 * n) as f64).sqrt();
    let speed_q = queries(&btf, 100_000, 0x5eed);
    // The same directions on one texel: one cluster's bases (708 KB at 8 components) stay in
    // cache, as they largely do for the light samples of one pixel.
    let one_texel: Vec<Query> = speed_q.iter().map(|x| Query { texel: 0, s: 0.5, t: 0.5, ..*x }).collect();
    let mut md = String::from(
        "| scheme | tap pairs | M look-ups/s, random texels (1 core) | ns / look-up | M look-ups/s, one texel | M look-ups/s, shading pattern | M look-ups/s, frame-like tile | RMS error | relative RMS | max error | RMS error, uncompressed table |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let mut speed_series = Vec::new();
    let mut best: Option<(f64, &str)> = None;
    for scheme in Scheme::ALL {
        let secs = if quick { 0.2 } else { 1.0 };
        let rate = lookups_per_second(&btf, scheme, &speed_q, secs, 1);
        let rate_one = lookups_per_second(&btf, scheme, &one_texel, secs, 1);
        let rate_hit = lookups_per_second(&btf, scheme, &speed_q, secs, LIGHTS);
        let rate_tile = tile_lookups_per_second(&btf, scheme, secs);
        let look = |x: &Query| {
            btf.lookup(x.texel, &taps_dir(scheme, x.wi, Role::Incident), &taps_dir(scheme, x.wo, Role::Outgoing))
        };
        let (rms, max) = errors(&truth, &q, look);
        let (rms_raw, _) = errors(&truth, &q, |x| {
            raw.lookup(x.texel, &taps_dir(scheme, x.wi, Role::Incident), &taps_dir(scheme, x.wo, Role::Outgoing))
        });
        let taps = [1, 16, 9][Scheme::ALL.iter().position(|&s| s == scheme).unwrap_or(0)];
        let ns = 1e3 / rate;
        let _ = writeln!(
            md,
            "| {} | {taps} | {rate:.2} | {ns:.1} | {rate_one:.2} | {rate_hit:.2} | {rate_tile:.2} | {rms:.3e} | {:.2} % | {max:.3e} | {rms_raw:.3e} |",
            scheme.name(),
            100.0 * rms / rms_truth
        );
        if best.is_none_or(|b| rms * ns < b.0) {
            best = Some((rms * ns, scheme.name()));
        }
        speed_series.push(Series { label: scheme.name().into(), points: vec![(rms, rate)] });
        rep.rows.push(Row {
            group: "btf".into(),
            scene: format!("{} {size}x{size}", kind.name()),
            method: scheme.name().into(),
            setting: format!("look-ups, random texels; {taps} tap pairs; one texel {rate_one:.2} M/s; shading pattern {rate_hit:.2} M/s; frame-like tile {rate_tile:.2} M/s; uncompressed-table rms {rms_raw:.3e}"),
            threads: Some(1),
            mrays_per_s: Some(rate),
            memory_bytes: Some(btf.bytes()),
            max_error: Some(max),
            rms_error: Some(rms),
            rays: Some(n),
            ..Row::default()
        });
    }
    let text = format!(
        "Leather, {size} x {size} texels, measured in {measure_s:.1} s (all cores), compressed (32 clusters x 8 \
         components, 16-bit bases: {:.1} MB) in {compress_s:.1} s. Each look-up: the taps of a random incident and \
         outgoing direction (uniform over the hemisphere to 88 degrees, so some beyond the 75-degree ring) and the \
         decompression of every tap pair, on one thread (time on the core, from the scheduler's account), over \
         100,000 random texel and direction pairs; then the same directions on one texel, whose cluster stays in \
         cache; then the shading pattern, as the renderer shades: 17 light directions per hit, each hit at a random \
         texture position (stochastic bilinear texel filter: one texel) seen from a random direction, whose \
         outgoing taps its lights share; then a frame-like tile: 64 x 64 pixels of a flat surface, a texel per \
         pixel, the view direction from an eye per pixel and 17 light directions fixed in the world (one pass's \
         environment samples), the coherence a rendered frame has. Errors against the \
         micro-geometry rendered at exactly those directions ({n} pairs; RMS of the true values {rms_truth:.3e}); \
         the last column interpolates the uncompressed table, so it holds the interpolation error alone. \
         Least error x time: {}.",
        btf.bytes() as f64 / 1e6,
        best.map_or("-", |b| b.1)
    );
    rep.section("BTF: interpolation schemes", &text);
    rep.markdown.push_str(&md);
    plot(
        &out.join("btf_lookups_vs_error.png"),
        "BTF look-ups: speed against error",
        "RMS error to ground truth",
        "M look-ups / s per core",
        &speed_series,
    )?;

    // 2. Compression: ratio against error over clusters and components.
    let sweep_raw = if quick { raw.clone() } else { RawBtf::measure(&MicroGeometry::new(kind, 16, 16)) };
    let clusters: &[usize] = if quick { &[1, 8] } else { &[1, 4, 16, 32] };
    let components: &[usize] = if quick { &[2, 8] } else { &[2, 4, 8, 16] };
    let mut md = String::from(
        "| clusters | components | MB | ratio | ratio at 256 x 256 | RMS error | relative RMS | max error | seconds |\n|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let mut series = Vec::new();
    for &c in clusters {
        let mut pts = Vec::new();
        for &k in components {
            let t = Instant::now();
            let b = compress(
                &sweep_raw,
                &CompressSettings { clusters: c, components: k, ..CompressSettings::default() },
                None,
            );
            let secs = t.elapsed().as_secs_f64();
            let ratio = b.raw_bytes() as f64 / b.bytes() as f64;
            // The same settings on the paper's 256 x 256 texels: bases shared by 16 x more texels.
            let big = 65_536usize;
            let bases = b.bytes() - b.texels() * (2 + 4 * b.stride());
            let big_ratio = (big * TEXEL_LEN * 4) as f64 / (big * (2 + 4 * b.stride()) + bases) as f64;
            let s = b.stats;
            let _ = writeln!(
                md,
                "| {} | {k} | {:.2} | {ratio:.2} | {big_ratio:.0} | {:.3e} | {:.2} % | {:.3e} | {secs:.1} |",
                b.clusters,
                b.bytes() as f64 / 1e6,
                s.rms_error,
                100.0 * s.rms_error / s.rms_value,
                s.max_error
            );
            pts.push((big_ratio, s.rms_error));
            rep.rows.push(Row {
                group: "btf".into(),
                scene: format!("{} {}x{}", kind.name(), sweep_raw.width, sweep_raw.height),
                method: "clustered PCA".into(),
                setting: format!(
                    "{} clusters x {k} components; ratio {ratio:.2} (at 256x256: {big_ratio:.0})",
                    b.clusters
                ),
                memory_bytes: Some(b.bytes()),
                build_s: Some(secs),
                max_error: Some(s.max_error),
                rms_error: Some(s.rms_error),
                ..Row::default()
            });
        }
        series.push(Series { label: format!("{c} clusters"), points: pts });
    }
    rep.section(
        "BTF: compression",
        &format!(
            "Clustered PCA of leather at {0} x {0} texels (k-means, then PCA per cluster). Errors over all \
             {0} x {0} x 81 x 81 x 3 values. The bases do not grow with the texture, so the measured ratio is low \
             at this size; the next column gives the ratio the same settings reach on 256 x 256 texels, the \
             paper's size (32 x 8 there: about 16 MB per material with the 16-bit bases).",
            sweep_raw.width
        ),
    );
    rep.markdown.push_str(&md);
    plot(
        &out.join("btf_compression.png"),
        "BTF clustered PCA: error against ratio (at 256 x 256)",
        "compression ratio",
        "RMS error",
        &series,
    )?;

    // 3. The cost of BTF shading in a frame: the teapot in leather against plain Phong.
    frame_cost(rep, &btf, quick)
}

fn frame_cost(rep: &mut Report, btf: &Btf, quick: bool) -> anyhow::Result<()> {
    let mut scene = scenes::teapot()?;
    let cam = scenes::teapot_camera(&scene);
    let path = data("envmaps/studio_small_03_1k.hdr");
    let (map, _) = import::envmap::load_envmap(&path).with_context(|| format!("bench data {}", path.display()))?;
    let samples = 16;
    scene.shading.environment = Some(Environment::new(map, samples));
    scene.shading.lights = vec![Light::Point { position: DVec3::new(2.0, -4.0, 6.0), intensity: DVec3::splat(20.0) }];
    scene.shading.btfs = vec![Arc::new(btf.clone())];
    let ts = TraceScene::build(&scene, &GeometrySettings::default());
    let (w, h) = if quick { (160, 120) } else { (480, 360) };
    let settings = RenderSettings { width: w, height: h, samples_per_pixel: 1 };
    let mut md = String::from("| material | ms / frame | M samples/s | shading share |\n|---|---:|---:|---:|\n");
    let mut base = None;
    let phong = Bsdf::Phong { diffuse: DVec3::new(0.25, 0.13, 0.07), specular: DVec3::splat(0.05), shininess: 18.0 };
    let mut cases = vec![("phong".to_string(), phong)];
    for scheme in Scheme::ALL {
        let mapping = BtfMapping { scale: 3.0, rotation: 0.0, scheme };
        cases.push((format!("btf {}", scheme.name()), Bsdf::Btf { btf: 0, mapping }));
    }
    for (label, bsdf) in cases {
        scene.shading.materials[0] = Material { bsdf, ..Material::default() };
        let frame = || render(&ts, &scene, &cam, &settings, &|_, _| {});
        std::hint::black_box(frame());
        let runs = if quick { 1 } else { 3 };
        let mut best = f64::INFINITY;
        for _ in 0..runs {
            let t = Instant::now();
            std::hint::black_box(frame());
            best = best.min(t.elapsed().as_secs_f64());
        }
        let rate = (w * h) as f64 / best / 1e6;
        let b = *base.get_or_insert(best);
        let share = if label == "phong" { "-".to_string() } else { format!("{:.0} %", 100.0 * (best - b) / best) };
        let _ = writeln!(md, "| {label} | {:.1} | {rate:.3} | {share} |", best * 1e3);
        rep.rows.push(Row {
            group: "btf".into(),
            scene: "teapot frame".into(),
            method: label,
            setting: format!("{w}x{h} 1 spp; {samples} env samples + 1 point light"),
            threads: Some(rayon::current_num_threads()),
            mrays_per_s: Some(rate),
            ..Row::default()
        });
    }
    rep.section(
        "BTF: shading cost in a frame",
        &format!(
            "The 32-patch teapot at {w} x {h}, 1 sample per pixel, on {} threads, lit by {samples} light samples of \
             the studio map and one point light, each with a shadow ray: plain Phong against the leather BTF \
             (texture 3 tiles per patch, stochastic bilinear texel filter: one texel per hit). The share is the \
             part of the frame time the BTF adds (negative: a BTF that is zero towards grazing light needs fewer \
             shadow rays than Phong's diffuse lobe); the errors of each scheme are those of the table above.",
            rayon::current_num_threads()
        ),
    );
    rep.markdown.push_str(&md);
    Ok(())
}
