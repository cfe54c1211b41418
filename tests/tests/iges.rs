//! IGES import end to end: a hand-made file (custom delimiters, Hollerith strings holding
//! them, a 124 chain, a 314 colour, a blanked and an unsupported entity) in LF and CRLF,
//! a truncated file, the sunglasses lens (1,521 exact Bézier patches, error measured against
//! the original NURBS) and a trimmed blade root (144 -> 142 -> 102 of 126 and 110 curves).

use std::path::{Path, PathBuf};

use glam::DVec3;
use import::iges::model::Model;
use import::iges::nurbs::NurbsSurface;
use import::iges::spline::SplineSurface;
use import::iges::{Options, load_iges, parse_iges};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/iges").join(name)
}

/// 80-column records of one section from free text (split into 72- or 64-column chunks).
fn records(letter: char, chunks: &[String]) -> Vec<String> {
    chunks.iter().enumerate().map(|(k, c)| format!("{c:<72}{letter}{:>7}", k + 1)).collect()
}

fn d_entry(etype: i32, pdata: usize, xf: i64, status: &str, colour: i64, pcount: usize) -> [String; 2] {
    [
        format!("{etype:>8}{pdata:>8}{:>8}{:>8}{:>8}{:>8}{xf:>8}{:>8}{status:>8}", 0, 0, 0, 0, 0),
        format!("{etype:>8}{:>8}{colour:>8}{pcount:>8}{:>8}{:>8}{:>8}{:>8}{:>8}", 0, 0, "", "", "", 0),
    ]
}

/// A bilinear 128 (unit square, z = 0), translated by a 124 that is itself rotated by another
/// 124, coloured by a 314; a blanked copy; an unsupported 196 (sphere). Delimiters `/` and `#`.
fn hand_made() -> String {
    let p = [
        "128/1/1/1/1/0/0/1/0/0/0./0./1./1./0./0./1./1./1./1./1./1./0./0./0./1./0./0./0./1./0./1./1./0./0./1./0./1.#",
        "124/1./0./0./10./0./1./0./0./0./0./1./0.#",
        "124/0./-1./0./0./1./0./0./0./0./0./1./0.#",
        "314/100./50./0./11HRED/WITH#/;#",
        "128/1/1/1/1/0/0/1/0/0/0./0./1./1./0./0./1./1./1./1./1./1./0./0./5./1./0./5./0./1./5./1./1./5./0./1./0./1.#",
        "196/1/3/0./1.#",
    ];
    let mut plines: Vec<String> = Vec::new();
    let mut d = Vec::new();
    let entities: [(i32, i64, &str, i64); 6] = [
        (128, 3, "00000000", -7),
        (124, 5, "00000000", 0),
        (124, 0, "00000000", 0),
        (314, 0, "00000200", 0),
        (128, 0, "01000000", 0),
        (196, 0, "00000000", 0),
    ];
    for (k, (text, (etype, xf, status, colour))) in p.iter().zip(entities).enumerate() {
        let chunks: Vec<String> = text.as_bytes().chunks(64).map(|c| String::from_utf8_lossy(c).into_owned()).collect();
        d.extend(d_entry(etype, plines.len() + 1, xf, status, colour, chunks.len()));
        for c in chunks {
            plines.push(format!("{c:<64}{:>8}", 2 * k + 1));
        }
    }
    let g = "1H/,1H#,5Hx/y#z,8Hhand.igs,4HTest,4Htest,32,38,6,308,15,4Htest,1.,2,2HMM,1,1.,13H260101.000000,1E-6,\
             10.,1Hx,1Hy,11,0#";
    let g = g.replace(',', "/");
    let gch: Vec<String> = g.as_bytes().chunks(72).map(|c| String::from_utf8_lossy(c).into_owned()).collect();
    let (s, g, d, p) =
        (records('S', &["hand-made".into()]), records('G', &gch), records('D', &d), records('P', &plines));
    let t = format!("S{:>7}G{:>7}D{:>7}P{:>7}", s.len(), g.len(), d.len(), p.len());
    let t = records('T', &[t]);
    [s, g, d, p, t].concat().join("\n") + "\n"
}

#[test]
fn hand_made_file_in_lf_and_crlf() {
    let text = hand_made();
    let crlf = text.replace('\n', "\r\n");
    for t in [&text, &crlf] {
        let r = parse_iges(t.as_bytes(), Path::new("hand.igs"), &Options::default()).expect("hand-made file parses");
        let m = Model::parse(t.as_bytes(), Path::new("hand.igs")).expect("model");
        assert_eq!((m.global.param_delim, m.global.record_delim), (b'/', b'#'));
        assert_eq!(m.global.fields[0].text, "x/y#z", "Hollerith with both delimiters inside");
        assert_eq!(m.global.units, "MM");
        let s = &r.scene;
        assert_eq!(s.patches.len(), 1, "the blanked 128 is not drawn");
        assert_eq!(r.report.blanked, 1);
        assert!(r.warnings.iter().any(|w| w.contains("type 196") && w.starts_with("hand.igs:")), "{:?}", r.warnings);
        // Translate by (10, 0, 0), then rotate 90 degrees about z: (x, y) -> (-y, x + 10).
        let p = s.patches[0].patch.eval(1.0, 0.0); // (s, t) = (1, 0): the point (1, 0, 0)
        assert!((p - DVec3::new(0.0, 11.0, 0.0)).length() < 1e-12, "{p}");
        let m = &s.shading.materials[s.patches[0].material as usize];
        assert_eq!(m.bsdf.diffuse(), DVec3::new(1.0, 0.5, 0.0));
        assert!(r.report.max_error < 1e-12);
    }
}

#[test]
fn truncated_file_names_file_and_line() {
    let bytes = std::fs::read(data("sunglasses_lens.igs")).expect("read");
    let cut = &bytes[..bytes.len() / 2];
    let lines = cut.iter().filter(|b| **b == b'\n').count();
    let e = parse_iges(cut, Path::new("cut.igs"), &Options::default()).expect_err("truncated").to_string();
    assert!(e.starts_with("cut.igs:") && e.contains("truncated"), "{e}");
    let line: usize = e.split(':').nth(1).and_then(|l| l.parse().ok()).unwrap_or(0);
    assert!(line == lines || line == lines + 1, "{e} (file has {lines} full lines)");
    // A parameter pointer out of range names the D line.
    let text = hand_made().replacen("     128       1       0", "     128    9999       0", 1);
    let r = parse_iges(text.as_bytes(), Path::new("bad.igs"), &Options::default()).expect("the rest imports");
    assert_eq!(r.report.failed, 1);
    assert!(r.warnings.iter().any(|w| w.contains("bad.igs:") && w.contains("out of range")), "{:?}", r.warnings);
    // A bad number names its P line.
    let text = hand_made().replacen("128/1/1/1/1/0/0/1/0/0/0./0./1./", "128/1/1/1/1/0/0/1/0/0/0./0x/1./", 1);
    let line = text.lines().position(|l| l.contains("0x/")).expect("edited line") + 1;
    let r = parse_iges(text.as_bytes(), Path::new("num.igs"), &Options::default()).expect("the rest imports");
    let want = format!("num.igs:{line}: 128 at D 1 skipped: entity 128 (D 1): parameter 11 `0x` is not a number");
    assert!(r.warnings.contains(&want), "{want} not in {:?}", r.warnings);
}

#[test]
fn sunglasses_lens_converts_exactly() {
    let path = data("sunglasses_lens.igs");
    let r = load_iges(&path, &Options::default()).expect("lens loads");
    assert_eq!(r.report.nurbs_surfaces, 9);
    assert_eq!(r.scene.patches.len(), 1521);
    assert_eq!((r.report.exact_pieces, r.report.approximated_pieces), (1521, 0));
    assert!(r.report.max_error < r.report.tolerance, "{}", r.report);
    assert!(r.report.max_error < 1e-9 * r.report.diagonal, "exact conversion: {}", r.report);
    assert_eq!(r.report.units, "IN");
    // Independent dense check: every patch against the original surface on a 17 x 17 grid.
    let bytes = std::fs::read(&path).expect("read");
    let m = Model::parse(&bytes, &path).expect("model");
    let surfaces: Vec<NurbsSurface> = m
        .entries
        .iter()
        .filter(|e| e.etype == 128)
        .map(|e| NurbsSurface::from_params(&m.params(e).expect("params")).expect("128"))
        .collect();
    let mut k = 0;
    let mut max: f64 = 0.0;
    for s in &surfaces {
        let [ds, dt] = s.domain();
        let (ns, nt) = (s.n[0] - s.deg[0], s.n[1] - s.deg[1]);
        let (ks, kt) = (&s.knots[0], &s.knots[1]);
        for j in 0..nt {
            for i in 0..ns {
                let patch = &r.scene.patches[k].patch;
                let (s0, s1) = (ks[s.deg[0] + i], ks[s.deg[0] + i + 1]);
                let (t0, t1) = (kt[s.deg[1] + j], kt[s.deg[1] + j + 1]);
                for b in 0..17 {
                    for a in 0..17 {
                        let (u, v) = (a as f64 / 16.0, b as f64 / 16.0);
                        let want = s.eval(s0 + (s1 - s0) * u, t0 + (t1 - t0) * v);
                        max = max.max((patch.eval(u, v) - want).length());
                    }
                }
                k += 1;
            }
        }
        assert!(ds[0] < ds[1] && dt[0] < dt[1]);
    }
    assert_eq!(k, 1521);
    assert!(max < 1e-9 * r.report.diagonal, "dense max error {max}");
}

#[test]
fn parametric_spline_surfaces_convert_exactly() {
    // surf114.igs: four entity-114 surfaces of 8x3, 6x3, 8x3 and 8x6 power-basis patches.
    let path = data("surf114.igs");
    let r = load_iges(&path, &Options::default()).expect("surf114 loads");
    assert_eq!(r.report.nurbs_surfaces, 4, "{}", r.report);
    assert_eq!(r.scene.patches.len(), 114);
    assert_eq!((r.report.exact_pieces, r.report.approximated_pieces), (114, 0));
    assert!(r.report.max_error < r.report.tolerance, "{}", r.report);
    assert_eq!(r.report.units, "INCH");
    // Inside each patch the Bézier form equals the file's power form to rounding; the patch
    // order (u segments outer) is right when neighbours meet: the file's own seams are C0 to
    // a few 1e-6 inch, a wrong order would open gaps of the model's size.
    let bytes = std::fs::read(&path).expect("read");
    let m = Model::parse(&bytes, &path).expect("model");
    let mut k = 0;
    let (mut inside, mut seam): (f64, f64) = (0.0, 0.0);
    for e in m.entries.iter().filter(|e| e.etype == 114) {
        let s = SplineSurface::from_params(&m.params(e).expect("params")).expect("114");
        let (nu, nv) = (s.tu.len() - 1, s.tv.len() - 1);
        for i in 0..nu {
            for j in 0..nv {
                let patch = &r.scene.patches[k].patch;
                let (u0, u1, v0, v1) = (s.tu[i], s.tu[i + 1], s.tv[j], s.tv[j + 1]);
                for (a, b) in [(0.25, 0.5), (0.5, 0.5), (0.9, 0.1), (0.1, 0.9)] {
                    let want = s.eval(u0 + (u1 - u0) * a, v0 + (v1 - v0) * b);
                    inside = inside.max((patch.eval(a, b) - want).length());
                }
                if i + 1 < nu {
                    let next = &r.scene.patches[k + nv].patch;
                    seam = seam.max((patch.eval(1.0, 0.5) - next.eval(0.0, 0.5)).length());
                }
                if j + 1 < nv {
                    seam = seam.max((patch.eval(0.5, 1.0) - r.scene.patches[k + 1].patch.eval(0.5, 0.0)).length());
                }
                k += 1;
            }
        }
    }
    assert_eq!(k, 114);
    assert!(inside < 1e-12 * r.report.diagonal, "inside {inside}");
    assert!(seam < 1e-4, "seam gap {seam}");
}

#[test]
fn trimmed_blade_root_loads_with_its_loop() {
    let r = load_iges(&data("bladex_root.iges"), &Options::default()).expect("root loads");
    let s = &r.scene;
    assert_eq!(r.report.trimmed_surfaces, 1, "{}", r.report);
    assert_eq!(s.trim_surfaces.len(), 1);
    assert_eq!(s.trim_surfaces[0].loops.len(), 1);
    assert_eq!(s.patches.len(), 79);
    assert_eq!(s.patch_trims.len(), 79);
    assert!(s.trim_surfaces[0].segment_count() >= 4, "{}", r.report);
    assert!(r.report.max_error < r.report.tolerance, "{}", r.report);
    assert!(r.report.max_trim_error < 1e-4, "{}", r.report);
    s.validate().expect("valid scene");
    // The loop is closed: each segment starts where the previous one ends.
    let segs = &s.trim_surfaces[0].loops[0].segments;
    let gap = (0..segs.len()).map(|i| (segs[i].start() - segs[(i + segs.len() - 1) % segs.len()].end()).length());
    let d = s.trim_surfaces[0].loops[0].segments.iter().map(|g| g.start().length()).fold(0.0, f64::max);
    assert!(gap.fold(0.0, f64::max) < 1e-6 * d.max(1.0), "open loop");
}

#[test]
fn crlf_rhino_file_loads() {
    let l = import::load(&data("testfile.igs")).expect("testfile loads");
    assert_eq!(l.scene.patches.len(), 1);
    assert!(l.report.expect("a report").to_string().starts_with("IGES: 1 surfaces"));
    // Its surface is named by a 406 form 15 property pointer after the 128's parameters.
    let o = l.scene.origin_of(0).expect("origin of patch 0");
    assert_eq!((o.entity, o.de_line, o.name.as_str(), o.degree, o.rational), (128, 7, "test", (1, 1), false));
    assert!(!o.approximated && o.max_error < 1e-12, "{o:?}");
    assert_eq!(l.scene.parts.len(), 1);
    assert_eq!(l.scene.parts[0].name, "testfile");
    assert_eq!(l.scene.parts[0].patches, vec![0..1]);
}

#[test]
fn every_patch_has_its_source_surface() {
    let r = load_iges(&data("surf114.igs"), &Options::default()).expect("surf114 loads");
    let s = &r.scene;
    assert_eq!(s.origins.len(), 4);
    let des: Vec<usize> = s.origins.iter().map(|o| o.de_line).collect();
    assert_eq!(des, [1, 3, 5, 7]);
    for p in 0..s.patches.len() as u32 {
        let o = s.origin_of(p).expect("every patch has an origin");
        assert_eq!((o.entity, o.degree, o.approximated), (114, (3, 3), false));
        assert!(o.max_error <= r.report.max_error);
    }
    assert_eq!(s.origins.iter().map(|o| o.patches.len()).sum::<usize>(), 114);
    assert!(s.origin_of(114).is_none());
}

#[test]
fn damaged_files_never_panic() {
    let bytes = std::fs::read(data("bladex_root.iges")).expect("read");
    let mut seed = 0x1e55u64;
    let mut next = |n: usize| {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 33) as usize) % n
    };
    let opts = Options::default();
    let (mut ok, mut err) = (0, 0);
    for k in 0..400 {
        let mut b = bytes.clone();
        match k % 4 {
            0 => b.truncate(next(bytes.len())),
            1 => {
                for _ in 0..4 {
                    let i = next(b.len());
                    b[i] = b"0123456789,;.-+HED 9"[next(20)];
                }
            }
            2 => {
                let i = next(b.len());
                b.drain(i..(i + 1 + next(40)).min(b.len()));
            }
            _ => {
                let i = next(b.len());
                b[i] = next(256) as u8;
            }
        }
        match parse_iges(&b, Path::new("damaged.igs"), &opts) {
            Ok(_) => ok += 1,
            Err(e) => {
                assert!(e.to_string().starts_with("damaged.igs"), "{e}");
                err += 1;
            }
        }
    }
    assert!(ok > 0 && err > 0, "{ok} loaded, {err} refused");
}

#[test]
fn unsupported_only_file_says_what_was_skipped() {
    let text = hand_made().replacen("     128       1       0", "     128    9999       0", 1);
    let dir = std::env::temp_dir().join(format!("iges-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let p = dir.join("only196.igs");
    std::fs::write(&p, text).expect("write");
    let e = import::load(&p).err().map(|e| e.to_string()).unwrap_or_default();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        e.contains("only196.igs: no surface this importer supports (1 failed; skipped entity types: type 196: 1)"),
        "{e}"
    );
}

/// Dense points of a model-space curve (126, 110 or a 102 of them).
fn model_curve_points(m: &Model, ptr: i64, out: &mut Vec<DVec3>) {
    let e = m.entry(ptr, 0).expect("curve entry");
    let p = m.params(e).expect("curve params");
    match e.etype {
        102 => {
            for k in 0..p.int(1).expect("count") as usize {
                model_curve_points(m, p.int(2 + k).expect("member"), out);
            }
        }
        110 => {
            let a = DVec3::new(p.real(1).expect("x"), p.real(2).expect("y"), p.real(3).expect("z"));
            let b = DVec3::new(p.real(4).expect("x"), p.real(5).expect("y"), p.real(6).expect("z"));
            out.extend((0..=2000).map(|k| a.lerp(b, k as f64 / 2000.0)));
        }
        126 => {
            let c = import::iges::nurbs::NurbsCurve::from_params(&p).expect("126");
            let [a, b] = c.domain();
            out.extend((0..=4000).map(|k| c.eval3(a + (b - a) * k as f64 / 4000.0)));
        }
        t => panic!("model-space curve type {t}"),
    }
}

#[test]
fn trim_loops_lie_on_the_model_space_curves() {
    // The (s, t) convention end to end: each trim segment point, mapped through the patch
    // whose rectangle holds it, must lie on the 142's own model-space curve.
    let path = data("bladex_root.iges");
    let r = load_iges(&path, &Options::default()).expect("root loads");
    let bytes = std::fs::read(&path).expect("read");
    let m = Model::parse(&bytes, &path).expect("model");
    let c142 = m.entries.iter().find(|e| e.etype == 142).expect("a 142");
    let cptr = m.params(c142).expect("142 params").int(4).expect("CPTR");
    let mut curve = Vec::new();
    model_curve_points(&m, cptr, &mut curve);
    let s = &r.scene;
    let mut max: f64 = 0.0;
    for seg in &s.trim_surfaces[0].loops[0].segments {
        for k in 0..=20 {
            let q = seg.eval(k as f64 / 20.0);
            let pt = s.patch_trims.iter().find(|t| {
                let inside = |x: f64, r: [f64; 2]| x >= r[0].min(r[1]) - 1e-12 && x <= r[0].max(r[1]) + 1e-12;
                inside(q.x, t.s) && inside(q.y, t.t)
            });
            let t = pt.expect("a patch holds every trim point");
            let (u, v) = ((q.x - t.s[0]) / (t.s[1] - t.s[0]), (q.y - t.t[0]) / (t.t[1] - t.t[0]));
            let p = s.patches[t.patch as usize].patch.eval(u.clamp(0.0, 1.0), v.clamp(0.0, 1.0));
            let d = curve.iter().map(|c| (*c - p).length()).fold(f64::INFINITY, f64::min);
            max = max.max(d);
        }
    }
    assert!(max < 1e-6 * r.report.diagonal, "trim points {max} from the model-space curve ({})", r.report);
}

#[test]
fn model_cache_round_trips_and_is_never_trusted_blindly() {
    use import::{LoadOptions, load_with};
    let dir = std::env::temp_dir().join(format!("freeform-cache-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let path = data("bladex_root.iges");
    let opts = LoadOptions { cache_dir: Some(dir.clone()), ..LoadOptions::default() };
    let from_cache = |l: &import::Loaded| l.warnings.iter().any(|w| w.contains("read from the model cache"));
    let first = load_with(&path, &opts).expect("converts");
    assert!(!from_cache(&first));
    let second = load_with(&path, &opts).expect("reads the cache");
    assert!(from_cache(&second), "{:?}", second.warnings);
    assert_eq!(second.scene.patches, first.scene.patches);
    assert_eq!(second.scene.trim_surfaces, first.scene.trim_surfaces);
    assert_eq!(second.scene.patch_trims, first.scene.patch_trims);
    assert_eq!((&second.scene.origins, &second.scene.parts), (&first.scene.origins, &first.scene.parts));
    let (a, b) = (first.report.expect("report"), second.report.expect("report"));
    assert_eq!((a.patches, a.trim_segments, a.max_error, a.units), (b.patches, b.trim_segments, b.max_error, b.units));
    // Another tolerance is another conversion.
    let finer = load_with(&path, &LoadOptions { tolerance: 1e-6, ..opts.clone() }).expect("converts");
    assert!(!from_cache(&finer));
    // A flipped byte in the payload: detected, converted again, warned, and the file rewritten.
    let files: Vec<_> = std::fs::read_dir(&dir).expect("cache dir").map(|e| e.expect("entry").path()).collect();
    assert_eq!(files.len(), 2, "{files:?}");
    for f in &files {
        let mut bytes = std::fs::read(f).expect("read cache");
        let k = bytes.len() / 2;
        bytes[k] ^= 0x40;
        std::fs::write(f, &bytes).expect("write");
    }
    let rebuilt = load_with(&path, &opts).expect("rebuilds");
    assert!(!from_cache(&rebuilt));
    assert!(rebuilt.warnings.iter().any(|w| w.contains("corrupt") && w.contains("rebuilt")), "{:?}", rebuilt.warnings);
    assert_eq!(rebuilt.scene.patches, first.scene.patches);
    assert!(from_cache(&load_with(&path, &opts).expect("cached again")));
    // A truncated cache and one of another format version are rebuilt too.
    let source = std::fs::read(&path).expect("read source");
    let f =
        import::cache::cache_path(&dir, &path, &import::cache::CacheKey::new(&source, opts.tolerance, opts.conversion));
    let bytes = std::fs::read(&f).expect("read cache");
    std::fs::write(&f, &bytes[..bytes.len() / 3]).expect("truncate");
    assert!(!from_cache(&load_with(&path, &opts).expect("rebuilds after truncation")));
    let mut bytes = std::fs::read(&f).expect("read cache");
    bytes[8] = bytes[8].wrapping_add(1); // the format version
    std::fs::write(&f, &bytes).expect("write");
    let l = load_with(&path, &opts).expect("rebuilds an old version");
    assert!(!from_cache(&l));
    assert!(l.warnings.iter().any(|w| w.contains("cache format")), "{:?}", l.warnings);
    assert!(from_cache(&load_with(&path, &opts).expect("cached again")));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fuzzer_findings_stay_fixed() {
    // Inputs `cargo fuzz run iges_parse` (import/fuzz) once crashed the reader with: each must
    // now load or be refused with an error naming the file, without a panic.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/fuzz/iges_parse");
    let mut n = 0;
    for f in std::fs::read_dir(&dir).expect("fuzz regression folder") {
        let path = f.expect("entry").path();
        let bytes = std::fs::read(&path).expect("read");
        if let Err(e) = parse_iges(&bytes, &path, &Options::default()) {
            assert!(e.to_string().contains(&*path.to_string_lossy()), "{e}");
        }
        n += 1;
    }
    assert!(n >= 1);
}

#[test]
fn scene_file_iges_objects_take_the_callers_options_and_cache() {
    let knob = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/occ/knob.igs");
    let dir = std::env::temp_dir().join(format!("freeform-scene-iges-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let scene = dir.join("two.toml");
    let object = |x: i32| format!("[[object]]\nfile = \"{}\"\ntranslate = [{x}, 0, 0]\n", knob.display());
    std::fs::write(&scene, object(0) + &object(200)).expect("write");
    let opts = import::LoadOptions { cache_dir: Some(dir.join("cache")), ..Default::default() };
    let cached = |l: &import::Loaded| l.warnings.iter().filter(|w| w.contains("read from the model cache")).count();
    let first = import::load_with(&scene, &opts).expect("loads");
    assert_eq!(cached(&first), 0, "{:?}", first.warnings);
    let again = import::load_with(&scene, &opts).expect("loads");
    assert_eq!(cached(&again), 1, "read from the cache, once for both objects: {:?}", again.warnings);
    assert_eq!(again.scene.patches.len(), first.scene.patches.len());
    // The caller's conversion reaches the objects.
    let bicubic = import::LoadOptions { conversion: import::iges::Conversion::Bicubic, ..Default::default() };
    let b = import::load_with(&scene, &bicubic).expect("loads");
    assert!(b.scene.patches.iter().all(|p| matches!(p.patch, renderer::geometry::patch::Patch::Bicubic(_))));
    assert!(first.scene.patches.iter().any(|p| matches!(p.patch, renderer::geometry::patch::Patch::Rational(_))));
    let _ = std::fs::remove_dir_all(&dir);
}
