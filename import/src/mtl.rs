//! Wavefront MTL material libraries: `newmtl`, `Kd`, `Ks`, `Ns` and the diffuse texture
//! `map_Kd` (with its `-s` scale; PNG or JPEG next to the library) become [`Material`]s;
//! every other statement (`Ka`, `illum`, other maps, ...) is ignored. A material without `Ks`
//! has no highlight (MTL terms that are absent contribute nothing). As the MTL specification
//! has it, the texture multiplies `Kd`; OBJ `vt` coordinates place it.

use std::path::Path;

use glam::{DVec2, DVec3};
use renderer::material::bsdf::{Bsdf, DEFAULT_PHONG};
use renderer::scene::Material;

use crate::error::{ImportError, warning};
use crate::text::parse_f64;
use crate::texture::load_texture;

/// The materials of an MTL file, in file order (a repeated name replaces the earlier one).
/// A `map_Kd` image that cannot be read, or options this reader does not apply, are
/// warnings pushed to `warnings` naming the file and line; the material keeps its `Kd`.
pub fn parse_mtl(text: &str, file: &Path, warnings: &mut Vec<String>) -> Result<Vec<Material>, ImportError> {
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
            let bsdf = Bsdf::Phong { diffuse: DEFAULT_PHONG.0, specular: DVec3::ZERO, shininess: DEFAULT_PHONG.2 };
            out.push(Material { name: name.to_owned(), bsdf, texture: None });
            continue;
        }
        if !matches!(key, "Kd" | "Ks" | "Ns" | "map_Kd") {
            continue;
        }
        let Some(m) = out.last_mut() else {
            return Err(ImportError::at(file, line, format!("`{key}` before any `newmtl`")));
        };
        // Every MTL material is Phong, Ks its highlight's peak as in `Bsdf::Phong`.
        let Bsdf::Phong { diffuse, specular, shininess } = &mut m.bsdf else { continue };
        match key {
            "Kd" => *diffuse = color(&args, file, line, key)?,
            "Ks" => *specular = color(&args, file, line, key)?,
            "map_Kd" => {
                let (name, scale) = map_statement(&args, file, line, warnings)?;
                let path = file.parent().unwrap_or(Path::new(".")).join(name.replace('\\', "/"));
                match load_texture(&path, scale) {
                    Ok(t) => m.texture = Some(t),
                    Err(e) => warnings.push(warning(
                        file,
                        Some(line),
                        &format!("{e}; material `{}` uses its `Kd` colour", m.name),
                    )),
                }
            }
            _ => {
                if args.len() != 1 {
                    return Err(ImportError::at(file, line, format!("`Ns` takes 1 number, found {}", args.len())));
                }
                let ns = parse_f64(args[0], file, line, "Ns")?;
                if !(0.0..=f32::MAX as f64).contains(&ns) {
                    return Err(ImportError::at(file, line, format!("`Ns` must be 0 to {:e}, found {ns}", f32::MAX)));
                }
                *shininess = ns;
            }
        }
    }
    Ok(out)
}

/// A map statement's file name (the words after the options, spaces kept) and its `-s`
/// scale in `u` and `v`. The options of the MTL specification are skipped with their
/// arguments, with a warning for those that change the lookup (`-o`, `-t`, `-clamp on`,
/// `-mm`) since this reader does not apply them.
fn map_statement(
    args: &[&str],
    file: &Path,
    line: usize,
    warnings: &mut Vec<String>,
) -> Result<(String, DVec2), ImportError> {
    let mut scale = DVec2::ONE;
    let mut i = 0;
    while i < args.len() && args[i].starts_with('-') {
        let opt = args[i];
        i += 1;
        // Options of up to three numbers (`-o`, `-s`, `-t`) take as many as follow.
        let numbers = |i: &mut usize| {
            let mut v = Vec::new();
            while v.len() < 3 && *i < args.len() && args[*i].parse::<f64>().is_ok_and(f64::is_finite) {
                v.push(args[*i].parse::<f64>().unwrap_or(0.0));
                *i += 1;
            }
            v
        };
        match opt {
            "-s" => match numbers(&mut i)[..] {
                [s] => scale = DVec2::splat(s),
                [su, sv] | [su, sv, _] => scale = DVec2::new(su, sv),
                _ => return Err(ImportError::at(file, line, "`map_Kd -s` takes 1 to 3 numbers")),
            },
            "-o" | "-t" => {
                numbers(&mut i);
                warnings.push(warning(file, Some(line), &format!("`map_Kd {opt}` is not applied")));
            }
            "-mm" => {
                i += 2;
                warnings.push(warning(file, Some(line), "`map_Kd -mm` is not applied"));
            }
            "-clamp" => {
                if args.get(i) == Some(&"on") {
                    warnings.push(warning(file, Some(line), "`map_Kd -clamp on` is not applied: the texture repeats"));
                }
                i += 1;
            }
            "-blendu" | "-blendv" | "-bm" | "-boost" | "-cc" | "-imfchan" | "-texres" => i += 1,
            _ => return Err(ImportError::at(file, line, format!("`map_Kd`: unknown option `{opt}`"))),
        }
    }
    let name = args.get(i..).unwrap_or(&[]).join(" ");
    if name.is_empty() {
        return Err(ImportError::at(file, line, "`map_Kd` without a file name"));
    }
    Ok((name, scale))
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
    if !(c.max_element() <= f32::MAX as f64) {
        return Err(ImportError::at(
            file,
            line,
            format!(
                "`{key}` {:e} is out of range: colours are kept in single precision (at most {:e})",
                c.max_element(),
                f32::MAX
            ),
        ));
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn materials_and_errors() {
        let text = "# a library\nnewmtl red\nKa 0 0 0\nKd 0.8 0.1 0.1\nKs 0.5\nNs 60\nillum 2\n\nnewmtl plain\nKd 0.5 0.5 0.5\n";
        let m = parse_mtl(text, Path::new("m.mtl"), &mut Vec::new()).expect("parses");
        assert_eq!(m.len(), 2);
        assert_eq!(m[0].name, "red");
        assert_eq!(
            m[0].bsdf,
            Bsdf::Phong { diffuse: DVec3::new(0.8, 0.1, 0.1), specular: DVec3::splat(0.5), shininess: 60.0 }
        );
        assert_eq!(m[1].name, "plain");
        assert!(matches!(m[1].bsdf, Bsdf::Phong { specular: DVec3::ZERO, .. }));
        let e = |t: &str| {
            parse_mtl(t, Path::new("bad.mtl"), &mut Vec::new()).map_or_else(|e| e.to_string(), |_| String::new())
        };
        assert!(e("Kd 1 1 1\n").starts_with("bad.mtl:1: `Kd` before any `newmtl`"));
        assert!(e("newmtl a\n\nKd 1 x 1\n").starts_with("bad.mtl:3: Kd `x` is not a number"));
        assert!(e("newmtl a\nKs 1 1\n").starts_with("bad.mtl:2: `Ks` takes 1 or 3 numbers, found 2"));
        assert!(e("newmtl a\nNs nan\n").starts_with("bad.mtl:2: Ns `nan` is not a finite number"));
        assert!(e("newmtl a\nNs -1\n").starts_with("bad.mtl:2: `Ns` must be 0 to"));
        assert!(e("newmtl a\nKd 1e300 0 0\n").starts_with("bad.mtl:2: `Kd` 1e300 is out of range"));
        assert!(e("newmtl\n").starts_with("bad.mtl:1: `newmtl` without a name"));
    }

    #[test]
    fn map_kd_loads_the_texture_next_to_the_library_and_warns_for_what_it_cannot() {
        let dir = std::env::temp_dir().join(format!("freeform-mtl-map-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let img =
            image::RgbImage::from_fn(2, 2, |x, y| image::Rgb(if (x + y) % 2 == 0 { [255, 0, 0] } else { [255; 3] }));
        img.save(dir.join("check er.png")).expect("save png");
        let lib = dir.join("m.mtl");
        let text = "newmtl wood\nKd 1 1 1\nmap_Kd -blendu off -s 4 2 1 check er.png\n\
                    newmtl lost\nKd 0.5\nmap_Kd -o 0.5 0.5 gone.png\n";
        let mut warnings = Vec::new();
        let m = parse_mtl(text, &lib, &mut warnings).expect("parses");
        let t = m[0].texture.as_ref().expect("the texture");
        assert_eq!((t.width, t.height, t.scale), (2, 2, DVec2::new(4.0, 2.0)));
        assert!(t.file.ends_with("check er.png"), "{}", t.file);
        assert_eq!(t.texels[0], glam::Vec3::new(1.0, 0.0, 0.0));
        // A missing image keeps the material's Kd; the offset is named as not applied.
        assert!(m[1].texture.is_none() && m[1].bsdf.diffuse() == DVec3::splat(0.5));
        assert_eq!(warnings.len(), 2, "{warnings:?}");
        assert!(warnings[0].contains("m.mtl:6") && warnings[0].contains("-o"), "{warnings:?}");
        assert!(warnings[1].contains("m.mtl:6") && warnings[1].contains("gone.png"), "{warnings:?}");
        let e = |t: &str| parse_mtl(t, &lib, &mut Vec::new()).map_or_else(|e| e.to_string(), |_| String::new());
        assert!(e("newmtl a\nmap_Kd -s 2\n").contains("m.mtl:2: `map_Kd` without a file name"));
        assert!(e("newmtl a\nmap_Kd -zz 1 a.png\n").contains("m.mtl:2: `map_Kd`: unknown option `-zz`"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
