//! Wavefront OBJ triangle meshes: `v`, `vn`, `vt` (texture coordinates `u v`), `f` with
//! `v`, `v/vt`, `v//vn` or `v/vt/vn` and negative (relative) indices, polygons
//! fan-triangulated; `g`, `o` and `s` accepted; `mtllib` libraries read next to the file and
//! `usemtl` materials. Other statements are skipped with one warning per keyword.

use std::collections::HashMap;
use std::path::Path;

use glam::{DVec2, DVec3};
use renderer::geometry::triangle::Triangle;
use renderer::scene::{Material, SceneTriangle};

use crate::error::{ImportError, read_text, warning};
use crate::mtl::parse_mtl;
use crate::text::{check_index, parse_f64};

/// An OBJ file's triangles; their `material` indexes `materials`, which holds only the
/// materials the faces use (plus a default for faces before any `usemtl`).
#[derive(Clone, Debug, Default)]
pub struct ObjMesh {
    pub triangles: Vec<SceneTriangle>,
    pub materials: Vec<Material>,
    /// `FILE:LINE: message` lines: missing libraries or materials, skipped statements.
    pub warnings: Vec<String>,
}

/// Parses OBJ `text`; `file` names it in messages and locates its `mtllib` files.
pub fn parse_obj(text: &str, file: &Path) -> Result<ObjMesh, ImportError> {
    let mut positions: Vec<DVec3> = Vec::new();
    let mut normals: Vec<DVec3> = Vec::new();
    let mut texcoords: Vec<DVec2> = Vec::new();
    let mut library: HashMap<String, Material> = HashMap::new();
    let mut used: HashMap<String, u32> = HashMap::new();
    let mut mesh = ObjMesh::default();
    let mut current: Option<u32> = None;
    let mut skipped: HashMap<String, usize> = HashMap::new();
    let (mut foreign_lines, mut first_foreign) = (0usize, 0usize);
    let dir = file.parent().unwrap_or(Path::new(""));

    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let content = raw.split('#').next().unwrap_or("").trim();
        let mut toks = content.split_whitespace();
        let Some(key) = toks.next() else { continue };
        let args: Vec<&str> = toks.collect();
        match key {
            "v" => {
                if !(3..=7).contains(&args.len()) {
                    return Err(ImportError::at(file, line, format!("`v` takes 3 to 7 numbers, found {}", args.len())));
                }
                let c = args
                    .iter()
                    .map(|a| parse_f64(a, file, line, "vertex coordinate"))
                    .collect::<Result<Vec<_>, _>>()?;
                positions.push(DVec3::new(c[0], c[1], c[2]));
            }
            "vn" => {
                if args.len() != 3 {
                    return Err(ImportError::at(file, line, format!("`vn` takes 3 numbers, found {}", args.len())));
                }
                let c = args
                    .iter()
                    .map(|a| parse_f64(a, file, line, "normal coordinate"))
                    .collect::<Result<Vec<_>, _>>()?;
                normals.push(DVec3::new(c[0], c[1], c[2]));
            }
            "vt" => {
                if !(1..=3).contains(&args.len()) {
                    return Err(ImportError::at(
                        file,
                        line,
                        format!("`vt` takes 1 to 3 numbers, found {}", args.len()),
                    ));
                }
                let c = args
                    .iter()
                    .map(|a| parse_f64(a, file, line, "texture coordinate"))
                    .collect::<Result<Vec<_>, _>>()?;
                texcoords.push(DVec2::new(c[0], c.get(1).copied().unwrap_or(0.0)));
            }
            "f" if args.len() > MAX_FACE_CORNERS => {
                // A fan of a huge polygon is a pathological BVH (every triangle shares a corner).
                mesh.warnings.push(warning(
                    file,
                    Some(line),
                    &format!("a face with {} corners (at most {MAX_FACE_CORNERS}) was skipped", args.len()),
                ));
            }
            "f" => {
                if args.len() < 3 {
                    return Err(ImportError::at(
                        file,
                        line,
                        format!("a face needs at least 3 vertices, found {}", args.len()),
                    ));
                }
                let counts = (positions.len(), texcoords.len(), normals.len());
                let corners = args.iter().map(|a| corner(a, counts, file, line)).collect::<Result<Vec<_>, _>>()?;
                let material = match current {
                    Some(m) => m,
                    None => *current.insert(use_material("default", &library, &mut used, &mut mesh.materials)),
                };
                let ns: Option<Vec<DVec3>> =
                    corners.iter().map(|c| c.2.map(|n| normals[n].normalize_or_zero())).collect();
                let uvs: Option<Vec<DVec2>> = corners.iter().map(|c| c.1.map(|t| texcoords[t])).collect();
                let ns = ns.filter(|ns| ns.iter().all(|n| *n != DVec3::ZERO));
                for k in 1..corners.len() - 1 {
                    let idx = [0, k, k + 1];
                    mesh.triangles.push(SceneTriangle {
                        tri: Triangle { v: idx.map(|j| positions[corners[j].0]) },
                        normals: ns.as_ref().map(|ns| idx.map(|j| ns[j])),
                        uv: uvs.as_ref().map(|t| idx.map(|j| t[j])),
                        material,
                    });
                }
            }
            "usemtl" => {
                let name = content[key.len()..].trim();
                if name.is_empty() {
                    return Err(ImportError::at(file, line, "`usemtl` without a name"));
                }
                if !library.contains_key(name) && !used.contains_key(name) {
                    mesh.warnings.push(warning(
                        file,
                        Some(line),
                        &format!("material `{name}` is not in any material library; using default values"),
                    ));
                }
                current = Some(use_material(name, &library, &mut used, &mut mesh.materials));
            }
            "mtllib" => {
                for name in &args {
                    let path = dir.join(name);
                    match read_text(&path) {
                        Ok(t) => library
                            .extend(parse_mtl(&t, &path, &mut mesh.warnings)?.into_iter().map(|m| (m.name.clone(), m))),
                        Err(e) => {
                            mesh.warnings.push(warning(file, Some(line), &format!("material library not loaded: {e}")))
                        }
                    }
                }
            }
            "g" | "o" | "s" => {}
            // Not an OBJ keyword: never echoed (a file named as OBJ may be anything, say a
            // link to /etc/passwd), only counted.
            _ if !looks_like_keyword(key) => {
                if foreign_lines == 0 {
                    first_foreign = line;
                }
                foreign_lines += 1;
            }
            _ => {
                let n = skipped.entry(key.to_owned()).or_insert(0);
                if *n == 0 {
                    mesh.warnings.push(warning(
                        file,
                        Some(line),
                        &format!("`{key}` statements are not supported and were skipped"),
                    ));
                }
                *n += 1;
            }
        }
    }
    if foreign_lines > 0 {
        if mesh.triangles.is_empty() {
            return Err(ImportError::at(
                file,
                first_foreign,
                format!(
                    "not an OBJ file: {foreign_lines} lines do not start with an OBJ statement and no face was read"
                ),
            ));
        }
        mesh.warnings.push(warning(
            file,
            Some(first_foreign),
            &format!("{foreign_lines} lines that do not start with an OBJ statement were skipped"),
        ));
    }
    Ok(mesh)
}

/// Polygons with more corners are skipped with a warning.
pub const MAX_FACE_CORNERS: usize = 4096;

/// Whether `key` could be an OBJ statement keyword (`v`, `usemtl`, `curv2`, ...).
fn looks_like_keyword(key: &str) -> bool {
    key.len() <= 16 && key.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_')
}

/// The index of material `name` in `materials`, adding it (from the library, or default
/// values under that name) on first use.
fn use_material(
    name: &str,
    library: &HashMap<String, Material>,
    used: &mut HashMap<String, u32>,
    materials: &mut Vec<Material>,
) -> u32 {
    *used.entry(name.to_owned()).or_insert_with(|| {
        let m = library.get(name).cloned().unwrap_or_else(|| Material { name: name.to_owned(), ..Material::default() });
        materials.push(m);
        materials.len() as u32 - 1
    })
}

/// One face corner `v`, `v/vt`, `v//vn` or `v/vt/vn`: 0-based position, texture coordinate
/// and normal indices.
fn corner(
    tok: &str,
    (nv, nt, nn): (usize, usize, usize),
    file: &Path,
    line: usize,
) -> Result<(usize, Option<usize>, Option<usize>), ImportError> {
    let parts: Vec<&str> = tok.split('/').collect();
    if parts.len() > 3 || parts[0].is_empty() {
        return Err(ImportError::at(
            file,
            line,
            format!("face vertex `{tok}` is not `v`, `v/vt`, `v//vn` or `v/vt/vn`"),
        ));
    }
    let v = resolve(parts[0], nv, tok, file, line, "vertex")?;
    let t = match parts.get(1).filter(|t| !t.is_empty()) {
        Some(t) => Some(resolve(t, nt, tok, file, line, "texture coordinate")?),
        None => None,
    };
    let n = match parts.get(2).filter(|n| !n.is_empty()) {
        Some(n) => Some(resolve(n, nn, tok, file, line, "normal")?),
        None => None,
    };
    Ok((v, t, n))
}

/// A 1-based or negative (counted back from the last defined) OBJ index, made 0-based.
fn resolve(s: &str, len: usize, tok: &str, file: &Path, line: usize, what: &str) -> Result<usize, ImportError> {
    let i: i64 = s.parse().map_err(|_| {
        ImportError::at(file, line, format!("face vertex `{tok}`: {what} index `{s}` is not an integer"))
    })?;
    let what = format!("face vertex `{tok}`: {what} index");
    if i < 0 {
        let back = i.unsigned_abs() as usize;
        if back > len {
            return Err(ImportError::at(
                file,
                line,
                format!("{what} {i} reaches before the first: {len} defined so far"),
            ));
        }
        return Ok(len - back);
    }
    check_index(i as usize, len, file, line, &what)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<ObjMesh, String> {
        parse_obj(text, Path::new("mesh.obj")).map_err(|e| e.to_string())
    }

    #[test]
    fn foreign_text_is_never_echoed_and_huge_faces_are_skipped() {
        // /etc/passwd named as an OBJ: refused without quoting a word of it.
        let passwd = "root:x:0:0:root:/root:/bin/bash\ndaemon:x:1:1:daemon:/usr/sbin:/usr/sbin/nologin\n";
        let e = parse(passwd).expect_err("not an OBJ");
        assert!(e.starts_with("mesh.obj:1: not an OBJ file: 2 lines"), "{e}");
        assert!(!e.contains("root") && !e.contains("daemon"), "{e}");
        // Among real statements such lines are counted, not quoted.
        let m = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nsecret:password\nf 1 2 3\n").expect("mesh");
        assert_eq!(m.triangles.len(), 1);
        assert_eq!(m.warnings.len(), 1, "{:?}", m.warnings);
        assert!(m.warnings[0].contains("mesh.obj:4: 1 lines that do not start") && !m.warnings[0].contains("secret"));
        // A million-corner face is skipped with a warning, not fanned into a million triangles.
        let mut t = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\n");
        t.push('f');
        for k in 0..1_000_000 {
            t.push_str([" 1", " 2", " 3"][k % 3]);
        }
        t.push_str("\nf 1 2 3\n");
        let m = parse(&t).expect("mesh");
        assert_eq!(m.triangles.len(), 1);
        assert!(
            m.warnings.iter().any(|w| w.contains("mesh.obj:4: a face with 1000000 corners (at most 4096) was skipped")),
            "{:?}",
            m.warnings
        );
    }

    #[test]
    fn faces_in_all_forms_and_fans() {
        let text = "# quad and triangle\no thing\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\n\
            vn 0 0 2\ng a\ns 1\nf 1 2 3 4\nf 1/1 2/2 3/3\nf 1//1 2//1 3//1\nf -4/-3/-1 -3/-2/-1 -2/-1/-1\nf 1/1/1 2/2 3/3/1\n";
        let m = parse(text).expect("parses");
        assert_eq!(m.triangles.len(), 6);
        assert_eq!(m.materials.len(), 1);
        assert_eq!(m.materials[0].name, "default");
        assert!(m.warnings.is_empty(), "{:?}", m.warnings);
        assert_eq!(m.triangles[1].tri.v, [DVec3::ZERO, DVec3::new(1.0, 1.0, 0.0), DVec3::new(0.0, 1.0, 0.0)]);
        assert_eq!(m.triangles[3].normals, Some([DVec3::Z; 3]));
        assert_eq!(m.triangles[4].tri.v, m.triangles[3].tri.v);
        assert_eq!(m.triangles[4].normals, Some([DVec3::Z; 3]));
        assert_eq!(m.triangles[5].normals, None, "a corner without a normal");
    }

    #[test]
    fn materials_from_the_library_and_missing_library_warns() {
        let dir = std::env::temp_dir().join(format!("import-obj-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        std::fs::write(dir.join("m.mtl"), "newmtl red\nKd 1 0 0\nKs 0.25 0.25 0.25\nNs 10\n").expect("write mtl");
        let text = "mtllib m.mtl\nmtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nusemtl red\nf 1 2 3\nusemtl blue\nf 3 2 1\nusemtl red\nf 1 2 3\nl 1 2\nl 2 3\n";
        let m = parse_obj(text, &dir.join("x.obj")).expect("parses");
        let _ = std::fs::remove_dir_all(&dir);
        let names: Vec<&str> = m.materials.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(names, ["default", "red", "blue"]);
        assert_eq!(m.materials[1].bsdf.diffuse(), DVec3::X);
        assert_eq!(m.triangles.iter().map(|t| t.material).collect::<Vec<_>>(), [0, 1, 2, 1]);
        assert_eq!(m.warnings.len(), 3, "{:?}", m.warnings);
        assert!(m.warnings[0].contains("x.obj:2: material library not loaded") && m.warnings[0].contains("gone.mtl"));
        assert!(m.warnings[1].contains("x.obj:9: material `blue`"));
        assert!(m.warnings[2].contains("x.obj:13: `l` statements"));
    }

    #[test]
    fn errors_name_file_and_line() {
        let base = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        let cases = [
            ("f 1 2 4\n", "mesh.obj:4: face vertex `4`: vertex index 4 is out of range: there are 3"),
            ("f 0 1 2\n", "mesh.obj:4: face vertex `0`: vertex index 0: indices start at 1"),
            ("f -4 1 2\n", "mesh.obj:4: face vertex `-4`: vertex index -4 reaches before the first"),
            ("f 1 2\n", "mesh.obj:4: a face needs at least 3 vertices, found 2"),
            ("f 1/1 2 3\n", "mesh.obj:4: face vertex `1/1`: texture coordinate index 1 is out of range: there are 0"),
            ("f 1//2 2 3\n", "mesh.obj:4: face vertex `1//2`: normal index 2 is out of range"),
            ("f 1/2/3/4 2 3\n", "mesh.obj:4: face vertex `1/2/3/4` is not"),
            ("f a 2 3\n", "mesh.obj:4: face vertex `a`: vertex index `a` is not an integer"),
            ("\nv 1 nan 0\n", "mesh.obj:5: vertex coordinate `nan` is not a finite number"),
            ("v 1 2\n", "mesh.obj:4: `v` takes 3 to 7 numbers, found 2"),
            ("vn 1 2 z\n", "mesh.obj:4: normal coordinate `z` is not a number"),
        ];
        for (tail, want) in cases {
            let e = parse(&format!("{base}{tail}")).err().unwrap_or_default();
            assert!(e.starts_with(want), "{tail:?}: {e}");
        }
    }
}
