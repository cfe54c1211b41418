//! Wavefront MTL material libraries: `newmtl`, `Kd`, `Ks` and `Ns` become
//! [`Material`]s; every other statement (`Ka`, `illum`, maps, ...) is ignored.
//! A material without `Ks` has no highlight (MTL terms that are absent contribute nothing).

use std::path::Path;

use glam::DVec3;
use renderer::scene::Material;

use crate::error::ImportError;
use crate::text::parse_f64;

/// The materials of an MTL file, in file order (a repeated name replaces the earlier one).
pub fn parse_mtl(text: &str, file: &Path) -> Result<Vec<Material>, ImportError> {
    let mut out: Vec<Material> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let content = raw.split('#').next().unwrap_or("").trim();
        let mut toks = content.split_whitespace();
        let Some(key) = toks.next() else { continue };
        let args: Vec<&str> = toks.collect();
        if key == "newmtl" {
            let name = content[key.len()..].trim();
            if name.is_empty() {
                return Err(ImportError::at(file, line, "`newmtl` without a name"));
            }
            out.retain(|m| m.name != name);
            out.push(Material { name: name.to_owned(), specular: DVec3::ZERO, ..Material::default() });
            continue;
        }
        if !matches!(key, "Kd" | "Ks" | "Ns") {
            continue;
        }
        let Some(m) = out.last_mut() else {
            return Err(ImportError::at(file, line, format!("`{key}` before any `newmtl`")));
        };
        match key {
            "Kd" => m.diffuse = color(&args, file, line, key)?,
            "Ks" => m.specular = color(&args, file, line, key)?,
            _ => {
                if args.len() != 1 {
                    return Err(ImportError::at(file, line, format!("`Ns` takes 1 number, found {}", args.len())));
                }
                let ns = parse_f64(args[0], file, line, "Ns")?;
                if ns < 0.0 {
                    return Err(ImportError::at(file, line, format!("`Ns` must not be negative, found {ns}")));
                }
                m.shininess = ns;
            }
        }
    }
    Ok(out)
}

/// `r g b`, or a single `r` meaning grey (the MTL spec lets `g` and `b` default to `r`).
fn color(args: &[&str], file: &Path, line: usize, key: &str) -> Result<DVec3, ImportError> {
    if args.first().is_some_and(|a| matches!(*a, "spectral" | "xyz")) {
        return Err(ImportError::at(file, line, format!("`{key} {}` is not supported, only RGB", args[0])));
    }
    let c = match args {
        [r] => DVec3::splat(parse_f64(r, file, line, key)?),
        [r, g, b] => {
            DVec3::new(parse_f64(r, file, line, key)?, parse_f64(g, file, line, key)?, parse_f64(b, file, line, key)?)
        }
        _ => return Err(ImportError::at(file, line, format!("`{key}` takes 1 or 3 numbers, found {}", args.len()))),
    };
    if c.min_element() < 0.0 {
        return Err(ImportError::at(file, line, format!("`{key}` must not be negative")));
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn materials_and_errors() {
        let text = "# a library\nnewmtl red\nKa 0 0 0\nKd 0.8 0.1 0.1\nKs 0.5\nNs 60\nillum 2\n\nnewmtl plain\nKd 0.5 0.5 0.5\n";
        let m = parse_mtl(text, Path::new("m.mtl")).expect("parses");
        assert_eq!(m.len(), 2);
        assert_eq!(
            (m[0].name.as_str(), m[0].diffuse, m[0].specular, m[0].shininess),
            ("red", DVec3::new(0.8, 0.1, 0.1), DVec3::splat(0.5), 60.0)
        );
        assert_eq!((m[1].name.as_str(), m[1].specular), ("plain", DVec3::ZERO));
        let e = |t: &str| parse_mtl(t, Path::new("bad.mtl")).map_or_else(|e| e.to_string(), |_| String::new());
        assert!(e("Kd 1 1 1\n").starts_with("bad.mtl:1: `Kd` before any `newmtl`"));
        assert!(e("newmtl a\n\nKd 1 x 1\n").starts_with("bad.mtl:3: Kd `x` is not a number"));
        assert!(e("newmtl a\nKs 1 1\n").starts_with("bad.mtl:2: `Ks` takes 1 or 3 numbers, found 2"));
        assert!(e("newmtl a\nNs nan\n").starts_with("bad.mtl:2: Ns `nan` is not a finite number"));
        assert!(e("newmtl a\nNs -1\n").starts_with("bad.mtl:2: `Ns` must not be negative"));
        assert!(e("newmtl\n").starts_with("bad.mtl:1: `newmtl` without a name"));
    }
}
