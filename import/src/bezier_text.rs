//! The two classic plain-text formats of bicubic Bézier patch sets, read into
//! [`BezierPatch`]es (`cp[4 j + i]`, the 16 indices of a patch line taken row by row).
//!
//! - Utah/Newell: line 1 the patch count `N`; `N` lines of 16 comma-separated 1-based vertex
//!   indices; the vertex count `M`; `M` lines `x,y,z`.
//! - DEC 1990 tea set: a title line; `#vertices #objects #patches [#patches...]`; numbered
//!   vertex lines `i x y z`; one line per patch of 16 whitespace-separated 1-based indices,
//!   the first prefixed with `-`.
//!
//! Blank lines are skipped in both.

use std::path::Path;

use glam::DVec3;
use renderer::geometry::bezier_patch::BezierPatch;
use renderer::geometry::surface::BezierSurface;

use crate::error::ImportError;
use crate::text::{check_index, content_lines, fields, last_line, parse_count, parse_vec3};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BezierTextFormat {
    Newell,
    Dec1990,
}

/// Which of the two formats `text` is in: Newell if its first line is a single integer,
/// DEC 1990 if its second line holds at least three integers.
pub fn detect_format(text: &str) -> Option<BezierTextFormat> {
    let mut lines = content_lines(text);
    let (_, first) = lines.next()?;
    let f = fields(first);
    if f.len() == 1 && f[0].parse::<usize>().is_ok() {
        return Some(BezierTextFormat::Newell);
    }
    let (_, second) = lines.next()?;
    let toks: Vec<&str> = second.split_whitespace().collect();
    (toks.len() >= 3 && toks.iter().all(|t| t.parse::<usize>().is_ok())).then_some(BezierTextFormat::Dec1990)
}

/// Parses either format, detected from the content; patches without area (control points
/// on one point or one line: no ray meets them) are left out with a warning.
pub fn parse_bezier_text(text: &str, file: &Path) -> Result<(Vec<BezierPatch>, Vec<String>), ImportError> {
    let patches = match detect_format(text) {
        Some(BezierTextFormat::Newell) => parse_newell(text, file),
        Some(BezierTextFormat::Dec1990) => parse_dec1990(text, file),
        None => Err(ImportError::at(
            file,
            content_lines(text).next().map_or(1, |(n, _)| n),
            "not a Bézier patch text file: expected a patch count on the first line (Utah format) \
             or a title line followed by `#vertices #objects #patches` (DEC 1990 format)",
        )),
    }?;
    let total = patches.len();
    let mut flat = Vec::new();
    let kept: Vec<BezierPatch> = patches
        .into_iter()
        .enumerate()
        .filter_map(|(k, p)| {
            let none = p.normal_grid().has_no_area();
            if none {
                flat.push(k + 1);
            }
            (!none).then_some(p)
        })
        .collect();
    if kept.is_empty() && total > 0 {
        return Err(ImportError::in_file(
            file,
            format!(
                "all {total} patches have no area (their control points lie on one point or line): nothing to trace"
            ),
        ));
    }
    let mut warnings = Vec::new();
    if !flat.is_empty() {
        let list: Vec<String> = flat.iter().take(10).map(|k| k.to_string()).collect();
        let more = if flat.len() > 10 { format!(" and {} more", flat.len() - 10) } else { String::new() };
        warnings.push(crate::error::warning(
            file,
            None,
            &format!(
                "{} of {total} patches have no area (their control points lie on one point or line) and are left out: patch {}{more}",
                flat.len(),
                list.join(", ")
            ),
        ));
    }
    Ok((kept, warnings))
}

/// The Utah/Newell format. Counts come from the file: what is allocated for them is bounded
/// by the bytes the file has (a line per item), so a huge count ends at the end of the file
/// with an error naming the line that gave it, not in an allocation.
pub fn parse_newell(text: &str, file: &Path) -> Result<Vec<BezierPatch>, ImportError> {
    let end = last_line(text);
    let eof = |what: String| ImportError::at(file, end, format!("unexpected end of file: {what}"));
    let mut lines = content_lines(text);
    let (count_line, s) = lines.next().ok_or_else(|| ImportError::in_file(file, "the file is empty"))?;
    let n = single_count(s, file, count_line, "patch count")?;
    if n == 0 {
        return Err(ImportError::at(file, count_line, "the patch count is 0"));
    }
    let mut nets = Vec::with_capacity(n.min(text.len() / 32));
    for k in 0..n {
        let (l, s) =
            lines.next().ok_or_else(|| eof(format!("line {count_line} gives {n} patches, the file has {k}")))?;
        let f = fields(s);
        if f.len() != 16 {
            return Err(ImportError::at(
                file,
                l,
                format!("patch {} of {n}: expected 16 vertex indices, found {} fields", k + 1, f.len()),
            ));
        }
        let mut net = [0usize; 16];
        for (slot, tok) in net.iter_mut().zip(&f) {
            *slot = parse_count(tok, file, l, "vertex index")?;
        }
        nets.push((l, net));
    }
    let (vcount_line, s) = lines.next().ok_or_else(|| eof(format!("the vertex count after the {n} patches")))?;
    let m = single_count(s, file, vcount_line, "vertex count")?;
    let mut verts = Vec::with_capacity(m.min(text.len() / 6));
    for k in 0..m {
        let (l, s) =
            lines.next().ok_or_else(|| eof(format!("line {vcount_line} gives {m} vertices, the file has {k}")))?;
        verts.push(parse_vec3(&fields(s), file, l, "vertex")?);
    }
    if let Some((l, _)) = lines.next() {
        return Err(ImportError::at(file, l, format!("unexpected content after the {m} vertices")));
    }
    nets.iter().map(|&(l, net)| make_patch(&net, &verts, file, l)).collect()
}

/// The DEC 1990 tea set format.
pub fn parse_dec1990(text: &str, file: &Path) -> Result<Vec<BezierPatch>, ImportError> {
    let end = last_line(text);
    let eof = |what: String| ImportError::at(file, end, format!("unexpected end of file: {what}"));
    let mut lines = content_lines(text);
    lines.next().ok_or_else(|| ImportError::in_file(file, "the file is empty"))?;
    let (hl, s) = lines.next().ok_or_else(|| eof("no `#vertices #objects #patches` line".into()))?;
    let head: Vec<&str> = s.split_whitespace().collect();
    if head.len() < 3 {
        return Err(ImportError::at(
            file,
            hl,
            format!("expected `#vertices #objects #patches`, found {} fields", head.len()),
        ));
    }
    let counts = head.iter().map(|t| parse_count(t, file, hl, "count")).collect::<Result<Vec<_>, _>>()?;
    let (nv, np) = (counts[0], counts[2]);
    if let Some(&c) = counts[3..].iter().find(|&&c| c > np) {
        return Err(ImportError::at(file, hl, format!("an object's patch count {c} exceeds the total {np}")));
    }
    let mut verts = Vec::with_capacity(nv.min(text.len() / 8));
    for k in 1..=nv {
        let (l, s) =
            lines.next().ok_or_else(|| eof(format!("line {hl} gives {nv} vertices, the file has {}", k - 1)))?;
        let toks: Vec<&str> = s.split_whitespace().collect();
        if toks.len() != 4 {
            return Err(ImportError::at(
                file,
                l,
                format!("vertex {k} of {nv}: expected `number x y z`, found {} fields", toks.len()),
            ));
        }
        let label = parse_count(toks[0], file, l, "vertex number")?;
        if label != k {
            return Err(ImportError::at(file, l, format!("vertex numbered {label}, expected {k}")));
        }
        verts.push(parse_vec3(&toks[1..], file, l, "vertex")?);
    }
    let mut patches = Vec::with_capacity(np.min(text.len() / 32));
    for (l, s) in lines {
        if patches.len() == np {
            return Err(ImportError::at(file, l, format!("more patch lines than the {np} that line {hl} gives")));
        }
        let toks: Vec<&str> = s.split_whitespace().collect();
        if toks.len() != 16 {
            return Err(ImportError::at(
                file,
                l,
                format!("patch {}: expected 16 vertex indices, found {} fields", patches.len() + 1, toks.len()),
            ));
        }
        let mut net = [0usize; 16];
        for (k, (slot, tok)) in net.iter_mut().zip(&toks).enumerate() {
            let tok = if k == 0 { tok.strip_prefix('-').unwrap_or(tok) } else { tok };
            *slot = parse_count(tok, file, l, "vertex index")?;
        }
        patches.push(make_patch(&net, &verts, file, l)?);
    }
    if patches.len() < np {
        return Err(eof(format!("line {hl} gives {np} patches, the file has {}", patches.len())));
    }
    Ok(patches)
}

fn single_count(s: &str, file: &Path, line: usize, what: &str) -> Result<usize, ImportError> {
    let f = fields(s);
    if f.len() != 1 {
        return Err(ImportError::at(file, line, format!("expected the {what} alone, found {} fields", f.len())));
    }
    parse_count(f[0], file, line, what)
}

fn make_patch(net: &[usize; 16], verts: &[DVec3], file: &Path, line: usize) -> Result<BezierPatch, ImportError> {
    let mut cp = [DVec3::ZERO; 16];
    for (p, &i) in cp.iter_mut().zip(net) {
        *p = verts[check_index(i, verts.len(), file, line, "vertex index")?];
    }
    Ok(BezierPatch::new(cp))
}

#[cfg(test)]
mod tests {
    use super::*;
    use renderer::math::Aabb;

    fn model(name: &str) -> (String, std::path::PathBuf) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models").join(name);
        (std::fs::read_to_string(&path).unwrap_or_default(), path)
    }

    fn err(text: &str, name: &str) -> String {
        match parse_bezier_text(text, Path::new(name)) {
            Ok((p, _)) => format!("parsed {} patches", p.len()),
            Err(e) => e.to_string(),
        }
    }

    /// Patches whose control points all coincide (a file collapsed onto one point took 39 s
    /// to render at 64 x 48: every ray met every piece of every patch) are left out with a
    /// warning, or refused when nothing is left.
    #[test]
    fn patches_without_area_are_left_out_with_a_warning() {
        let net = (1..=16).map(|i| i.to_string()).collect::<Vec<_>>().join(",");
        let point = ["17"; 16].join(",");
        let mut grid = String::new();
        for j in 0..4 {
            for i in 0..4 {
                grid.push_str(&format!("{i},{j},{}\n", (i * j) as f64 * 0.1));
            }
        }
        let text = format!("3\n{net}\n{point}\n{point}\n17\n{grid}2,2,2\n");
        let (patches, warnings) = parse_bezier_text(&text, Path::new("p.txt")).expect("parses");
        assert_eq!(patches.len(), 1);
        assert_eq!(warnings.len(), 1);
        assert!(warnings[0].contains("p.txt") && warnings[0].contains("2 of 3 patches have no area"), "{warnings:?}");
        let collapsed = format!("2\n{point}\n{point}\n17\n{grid}2,2,2\n");
        let e = parse_bezier_text(&collapsed, Path::new("c.txt")).expect_err("nothing left").to_string();
        assert!(e.contains("c.txt") && e.contains("all 2 patches have no area"), "{e}");
    }

    #[test]
    fn newell_teapot_has_32_patches_and_its_bounds() {
        let (text, path) = model("teapot_newell_32patches_306verts.txt");
        assert_eq!(detect_format(&text), Some(BezierTextFormat::Newell));
        let patches = parse_bezier_text(&text, &path).map(|(p, _)| p).map_err(|e| e.to_string());
        let patches = patches.as_deref().unwrap_or(&[]);
        assert_eq!(patches.len(), 32);
        assert!(patches.iter().all(BezierPatch::is_finite));
        let b = patches.iter().fold(Aabb::EMPTY, |b, p| b.union(p.bounds()));
        assert_eq!(b.min, DVec3::new(-3.0, -2.0, 0.0));
        assert_eq!(b.max, DVec3::new(3.525, 2.0, 3.15));
        // Patch 1 starts with vertices 1..4 (row 0 along u); vertex 5 begins row 1.
        assert_eq!(patches[0].cp[0], DVec3::new(1.4, 0.0, 2.4));
        assert_eq!(patches[0].cp[1], DVec3::new(1.4, -0.784, 2.4));
        assert_eq!(patches[0].cp[4], DVec3::new(1.3375, 0.0, 2.53125));
        let distinct: std::collections::HashSet<[u64; 3]> =
            patches.iter().flat_map(|p| p.cp).map(|v| v.to_array().map(f64::to_bits)).collect();
        assert!(distinct.len() <= 306);
    }

    #[test]
    fn dec_tea_set_matches_the_headers() {
        for (name, n) in [("teapot_dec1990.txt", 28), ("teacup_dec1990.txt", 26), ("teaspoon_dec1990.txt", 16)] {
            let (text, path) = model(name);
            assert_eq!(detect_format(&text), Some(BezierTextFormat::Dec1990), "{name}");
            let patches = parse_bezier_text(&text, &path).map(|(p, _)| p).map_err(|e| e.to_string());
            assert_eq!(patches.as_ref().map(Vec::len), Ok(n), "{name}");
            assert!(patches.iter().flatten().all(BezierPatch::is_finite));
        }
        let (text, path) = model("teapot_dec1990.txt");
        let p = parse_dec1990(&text, &path).unwrap_or_default();
        assert_eq!(p.first().map(|p| p.cp[0]), Some(DVec3::new(0.397163, 0.638298, 0.0)));
        assert_eq!(p.first().map(|p| p.cp[15]), Some(DVec3::new(0.0, 0.638298, -0.425532)));
    }

    const NEWELL: &str = "1\n1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16\n16\n\
        0,0,0\n1,0,0\n2,0,0\n3,0,0\n0,1,0\n1,1,1\n2,1,1\n3,1,0\n\
        0,2,0\n1,2,1\n2,2,1\n3,2,0\n0,3,0\n1,3,0\n2,3,0\n3,3,0\n";

    #[test]
    fn small_newell_file_parses() {
        let (p, _) = parse_bezier_text(NEWELL, Path::new("n.txt")).unwrap_or_default();
        assert_eq!(p.len(), 1);
        assert_eq!(p[0].cp[5], DVec3::new(1.0, 1.0, 1.0));
        assert_eq!(p[0].cp[15], DVec3::new(3.0, 3.0, 0.0));
    }

    #[test]
    fn newell_errors_name_file_and_line() {
        // Truncated: 15 of 16 vertices; the file ends on line 18.
        let cut: String = NEWELL.lines().take(18).map(|l| format!("{l}\n")).collect();
        let e = err(&cut, "cut.txt");
        assert!(e.starts_with("cut.txt:18: unexpected end of file"), "{e}");
        // Index out of range and index 0 are reported on the patch line.
        let e = err(&NEWELL.replacen(",16\n", ",17\n", 1), "range.txt");
        assert!(e.starts_with("range.txt:2: vertex index 17 is out of range"), "{e}");
        let e = err(&NEWELL.replacen("1,2,3,", "0,2,3,", 1), "zero.txt");
        assert!(e.starts_with("zero.txt:2: vertex index 0"), "{e}");
        // NaN coordinate on line 9 (the sixth vertex).
        let e = err(&NEWELL.replacen("1,1,1", "1,nan,1", 1), "nan.txt");
        assert!(e.starts_with("nan.txt:9: vertex `nan` is not a finite number"), "{e}");
        let e = err(&NEWELL.replacen("1,1,1", "1,x,1", 1), "x.txt");
        assert!(e.starts_with("x.txt:9: vertex `x` is not a number"), "{e}");
        // Wrong field counts.
        let e = err(&NEWELL.replacen(",15,16", ",15", 1), "f.txt");
        assert!(e.starts_with("f.txt:2: patch 1 of 1: expected 16 vertex indices, found 15"), "{e}");
        let e = err(&NEWELL.replacen("1,1,1", "1,1", 1), "v.txt");
        assert!(e.starts_with("v.txt:9: vertex: expected 3 numbers, found 2"), "{e}");
        let e = err(&format!("{NEWELL}1,2,3\n"), "extra.txt");
        assert!(e.starts_with("extra.txt:20: unexpected content"), "{e}");
        let e = err("2\n1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16\n", "short.txt");
        assert!(e.starts_with("short.txt:2: unexpected end of file: line 1 gives 2 patches, the file has 1"), "{e}");
        let e = err("hello\nworld\n", "what.txt");
        assert!(e.starts_with("what.txt:1: not a Bézier patch text file"), "{e}");
    }

    const DEC: &str = "A patch\n16\t1\t1\t1\n\
        1 0 0 0\n2 1 0 0\n3 2 0 0\n4 3 0 0\n5 0 1 0\n6 1 1 1\n7 2 1 1\n8 3 1 0\n\
        9 0 2 0\n10 1 2 1\n11 2 2 1\n12 3 2 0\n13 0 3 0\n14 1 3 0\n15 2 3 0\n16 3 3 0\n\
        -1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16\n";

    #[test]
    fn dec_small_file_and_errors() {
        let (p, _) = parse_bezier_text(DEC, Path::new("d.txt")).unwrap_or_default();
        assert_eq!(p.len(), 1);
        assert_eq!(p[0].cp[6], DVec3::new(2.0, 1.0, 1.0));
        // Fewer patch lines than the header says.
        let e = err(&DEC.replacen("16\t1\t1\t1", "16\t1\t2\t2", 1), "few.txt");
        assert!(e.starts_with("few.txt:19: unexpected end of file: line 2 gives 2 patches, the file has 1"), "{e}");
        // More patch lines than the header says.
        let e = err(&format!("{DEC}-1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16\n"), "many.txt");
        assert!(e.starts_with("many.txt:20: more patch lines than the 1"), "{e}");
        let e = err(&DEC.replacen(" 15 16\n", " 15 99\n", 1), "range.txt");
        assert!(e.starts_with("range.txt:19: vertex index 99 is out of range: there are 16"), "{e}");
        let e = err(&DEC.replacen("6 1 1 1", "6 1 inf 1", 1), "inf.txt");
        assert!(e.starts_with("inf.txt:8: vertex `inf` is not a finite number"), "{e}");
        let e = err(&DEC.replacen("6 1 1 1", "7 1 1 1", 1), "num.txt");
        assert!(e.starts_with("num.txt:8: vertex numbered 7, expected 6"), "{e}");
        let e = err(&DEC.replacen(" 15 16\n", " 15\n", 1), "f.txt");
        assert!(e.starts_with("f.txt:19: patch 1: expected 16 vertex indices, found 15"), "{e}");
        let e = err(&DEC.replacen("16 3 3 0\n", "", 1), "cut.txt");
        assert!(e.starts_with("cut.txt:18: vertex 16 of 16: expected `number x y z`, found 16 fields"), "{e}");
        let e = err(&DEC.replacen("-1 2 3 4", "-1 -2 3 4", 1), "neg.txt");
        assert!(e.starts_with("neg.txt:19: vertex index `-2` is not a non-negative integer"), "{e}");
    }
}
