use std::path::PathBuf;

use super::*;

/// A fresh directory with the given files in it.
fn fixture(test: &str, files: &[(&str, &str)]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("import-scene-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    for (name, text) in files {
        std::fs::write(dir.join(name), text).expect("write fixture");
    }
    dir
}

const PATCH: &str = "1\n1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16\n16\n\
    0,0,0\n1,0,0\n2,0,0\n3,0,0\n0,1,0\n1,1,1\n2,1,1\n3,1,0\n\
    0,2,0\n1,2,1\n2,2,1\n3,2,0\n0,3,0\n1,3,0\n2,3,0\n3,3,0\n";
const OBJ: &str = "mtllib tri.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nusemtl blue\nf 1//1 2//1 3//1\n";
const MTL: &str = "newmtl blue\nKd 0.1 0.1 0.9\n";

const SCENE: &str = r#"# every feature
background = [0.1, 0.2, 0.3]
ambient = 0.02

[camera]
eye = [0, 2, 8]
target = [0, 0.5, 0]
fov = 30

[[material]]
name = "red"
diffuse = [0.8, 0.1, 0.1]
specular = 0.3
shininess = 60

[[material]]
name = "default"
diffuse = 0.5

[[light]]
kind = "directional"
direction = [0, 3, 4]
intensity = [1, 0.9, 0.8]

[[light]]
position = [0, 5, 0]
intensity = 20

[[object]]
file = "patch.txt"
material = "red"
translate = [0, 1, 0]
rotate = [-90, 0, 0]
scale = 2

[[object]]
file = "tri.obj"
translate = [10, 0, 0]
scale = [1, 1, -1]

[[object]]
file = "tri.obj"
material = "red"

[[object]]
plane = { center = [0, -1, 0], normal = [0, 2, 0], size = 4 }
"#;

fn load_scene(dir: &Path) -> Result<Loaded, String> {
    let file = dir.join("scene.toml");
    let text = std::fs::read_to_string(&file).map_err(|e| e.to_string())?;
    parse_scene(&text, &file).map_err(|e| e.to_string())
}

#[test]
fn every_feature_round_trips() {
    let dir = fixture("all", &[("scene.toml", SCENE), ("patch.txt", PATCH), ("tri.obj", OBJ), ("tri.mtl", MTL)]);
    let l = load_scene(&dir);
    let _ = std::fs::remove_dir_all(&dir);
    let Loaded { scene: s, warnings, .. } = l.expect("scene loads");
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(s.shading.background, DVec3::new(0.1, 0.2, 0.3));
    assert_eq!(s.shading.ambient, DVec3::splat(0.02));
    assert_eq!(s.camera, Some(Camera::look_at(DVec3::new(0.0, 2.0, 8.0), DVec3::new(0.0, 0.5, 0.0), DVec3::Y, 30.0)));
    let names: Vec<&str> = s.shading.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["default", "red", "blue"]);
    assert_eq!(s.shading.materials[0].bsdf.diffuse(), DVec3::splat(0.5));
    assert!(
        matches!(s.shading.materials[1].bsdf, Bsdf::Phong { specular, shininess: 60.0, .. } if specular == DVec3::splat(0.3))
    );
    assert_eq!(s.shading.materials[2].bsdf.diffuse(), DVec3::new(0.1, 0.1, 0.9));
    match s.shading.lights.as_slice() {
        [Light::Directional { towards, intensity }, Light::Point { position, intensity: point }] => {
            assert!((*towards - DVec3::new(0.0, 0.6, 0.8)).length() < 1e-12);
            assert_eq!(*intensity, DVec3::new(1.0, 0.9, 0.8));
            assert_eq!((*position, *point), (DVec3::new(0.0, 5.0, 0.0), DVec3::splat(20.0)));
        }
        l => panic!("lights {l:?}"),
    }
    // Control point (1, 1, 1): scaled by 2, z-up to y-up (x, z, -y), moved up by 1.
    assert_eq!(s.patches.len(), 1);
    assert_eq!(s.patches[0].material, 1);
    assert!((s.patches[0].patch.control_net()[5].truncate() - DVec3::new(2.0, 3.0, -2.0)).length() < 1e-12);
    assert!((s.patches[0].patch.control_net()[15].truncate() - DVec3::new(6.0, 1.0, -6.0)).length() < 1e-12);
    // The mirrored OBJ keeps its own material, its winding and its normals facing -z now.
    assert_eq!(s.triangles.len(), 4);
    let t = &s.triangles[0];
    assert_eq!(t.material, 2);
    assert!(t.tri.v.contains(&DVec3::new(10.0, 0.0, 0.0)) && t.tri.v.contains(&DVec3::new(11.0, 0.0, 0.0)));
    assert_eq!(t.normals, Some([DVec3::NEG_Z; 3]));
    assert!((t.tri.geometric_normal() - DVec3::NEG_Z).length() < 1e-12);
    assert_eq!(s.triangles[1].material, 1);
    // The plane: two triangles facing +y, 4 wide, at y = -1, in the default material.
    for t in &s.triangles[2..] {
        assert_eq!(t.material, 0);
        assert!(t.tri.v.iter().all(|v| v.y == -1.0 && v.x.abs() <= 2.0 + 1e-12 && v.z.abs() <= 2.0 + 1e-12));
        assert!((t.tri.geometric_normal() - DVec3::Y).length() < 1e-12);
    }
}

#[test]
fn missing_camera_keys_come_from_framing() {
    let text = "[camera]\nfov = 40\n[[object]]\nplane = { size = 2 }\n";
    let dir = fixture("frame", &[("scene.toml", text)]);
    let l = load_scene(&dir);
    let _ = std::fs::remove_dir_all(&dir);
    let c = l.expect("loads").scene.camera.expect("camera");
    assert_eq!((c.target, c.fov_y), (DVec3::ZERO, 40.0));
    assert!(c.eye.y > 0.0 && c.eye.z > 0.0);
}

/// Loads `scene` (with `patch.txt` next to it) and returns the error's text.
fn error(test: &str, scene: &str) -> String {
    let dir = fixture(test, &[("scene.toml", scene), ("patch.txt", PATCH)]);
    let l = load_scene(&dir);
    let _ = std::fs::remove_dir_all(&dir);
    let prefix = format!("{}{}", dir.display(), std::path::MAIN_SEPARATOR);
    match l {
        Ok(_) => "no error".into(),
        Err(e) => e.strip_prefix(&prefix).unwrap_or(&e).to_owned(),
    }
}

#[test]
fn errors_name_the_scene_file_and_line() {
    let obj = "[[object]]\nfile = \"patch.txt\"\n";
    let cases = [
        ("syntax", "ambient = 0.1\n[camera\neye = [0, 0, 1]\n", "scene.toml:2: "),
        ("unknown_key", "ambient = 0.1\nambiant = 0.2\n", "scene.toml:2: unknown field `ambiant`"),
        (
            "type",
            "ambient = \"bright\"\n",
            "scene.toml:1: invalid type: string \"bright\", expected a number or an array of 3 numbers",
        ),
        ("short", "background = [1, 2]\n", "scene.toml:1: invalid length 2, expected 3 numbers"),
        (
            "unknown_material",
            "[[material]]\nname = \"red\"\n\n[[object]]\nfile = \"patch.txt\"\nmaterial = \"blue\"\n",
            "scene.toml:6: unknown material `blue`; the scene defines default, red",
        ),
        (
            "twice",
            "[[material]]\nname = \"red\"\n[[material]]\nname = \"red\"\n",
            "scene.toml:4: material `red` is defined twice",
        ),
        (
            "direction",
            &format!("{obj}[[light]]\nkind = \"directional\"\ndirection = [0, 0, 0]\n"),
            "scene.toml:5: `direction` must be a finite vector of non-zero length",
        ),
        ("kind", &format!("{obj}[[light]]\nkind = \"spot\"\n"), "scene.toml:4: unknown variant `spot`"),
        (
            "light_both",
            &format!("{obj}[[light]]\nkind = \"point\"\nposition = [0, 1, 0]\ndirection = [0, 1, 0]\n"),
            "scene.toml:6: `direction` is for directional lights",
        ),
        (
            "fov",
            &format!("{obj}[camera]\neye = [0, 0, 5]\nfov = -10\n"),
            "scene.toml:5: `fov` must be between 0 and 180 degrees, found -10",
        ),
        (
            "negative",
            "[[material]]\nname = \"m\"\ndiffuse = [0.5, -0.1, 0]\n",
            "scene.toml:3: `diffuse` must be finite and not negative",
        ),
        ("scale", "[[object]]\nfile = \"patch.txt\"\nscale = [1, 0, 1]\n", "scene.toml:3: `scale` must not be zero"),
        ("plane_size", "[[object]]\nplane = { size = 0 }\n", "scene.toml:2: `size` must be positive, found 0"),
        (
            "file_and_plane",
            "\n[[object]]\nfile = \"patch.txt\"\nplane = {}\n",
            "scene.toml:2: an object needs exactly one of `file`, `plane` and `patches`",
        ),
        ("empty", "ambient = 0.1\n", "scene.toml: the scene has no geometry"),
        (
            "scene_in_scene",
            "[[object]]\nfile = \"other.toml\"\n",
            "scene.toml:2: object file `other.toml` is a scene file",
        ),
    ];
    for (test, scene, want) in cases {
        let e = error(test, scene);
        assert!(e.starts_with(want), "{test}: {e}");
    }
}

#[test]
fn missing_object_file_names_both_files() {
    let e = error("missing", "ambient = 0.1\n\n[[object]]\nfile = \"models/gone.txt\"\n");
    assert!(e.starts_with("scene.toml:4: cannot read object file `models/gone.txt` ("), "{e}");
    assert!(e.contains("gone.txt): "), "{e}");
}

#[test]
fn errors_inside_an_object_file_name_that_file() {
    let bad = PATCH.replacen("1,1,1", "1,nan,1", 1);
    let dir = fixture("nested", &[("scene.toml", "[[object]]\nfile = \"bad.txt\"\n"), ("bad.txt", &bad)]);
    let l = load_scene(&dir);
    let _ = std::fs::remove_dir_all(&dir);
    let e = l.err().unwrap_or_default();
    assert!(e.ends_with("bad.txt:9: vertex `nan` is not a finite number"), "{e}");
}

#[test]
fn trimmed_objects_inline_patches_and_their_errors() {
    let patch: Vec<String> = (0..16).map(|k| format!("[{}, {}, 0]", k % 4, k / 4)).collect();
    let patches = format!("patches = [[{}], [{}]]", patch.join(", "), patch.join(", "));
    let ok = format!(
        "[[object]]\n{patches}\nscale = [-1, 1, 1]\n[object.trim]\ngrid = [2, 1]\n\
         loops = [[ [[0, 0], [2, 0]], [[2, 0], [2, 1]], [[2, 1], [0, 1.001]], [[0, 1], [0, 0.5], [0, 0]] ]]\n\
         circles = [[0.5, 0.5, 0.2]]\n"
    );
    let dir = fixture("trim", &[("scene.toml", &ok)]);
    let l = crate::load(&dir.join("scene.toml")).expect("trimmed scene loads");
    assert_eq!((l.scene.patches.len(), l.scene.trim_surfaces.len()), (2, 1));
    assert_eq!(l.scene.trim_surfaces[0].loops.len(), 2);
    // Mirrored by the scale: u runs backwards over each patch's s range.
    assert_eq!(l.scene.patch_trims[1].s, [2.0, 1.0]);
    assert_eq!(l.scene.patch_trims[1].t, [0.0, 1.0]);
    // The gap of 0.001 is closed with a warning naming the line of the trim table.
    assert!(l.warnings.iter().any(|w| w.contains("scene.toml:4") && w.contains("gap")), "{:?}", l.warnings);
    for (bad, want) in [
        ("grid = [3, 1]\ncircles = [[0.5, 0.5, 0.2]]", "does not match the object's 2 patches"),
        ("circles = [[0.5, 0.5, -1]]", "positive radius"),
        ("loops = [[ [[0, 0]] ]]", "a segment has 2 to 4"),
        ("polygons = [[[0, 0], [1, 0]]]", "at least 3"),
        ("", "needs at least one of"),
    ] {
        let text = format!("[[object]]\n{patches}\n[object.trim]\n{bad}\n");
        let dir = fixture("trim-bad", &[("scene.toml", &text)]);
        let e = crate::load(&dir.join("scene.toml")).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains(want) && e.contains("scene.toml:"), "{bad}: {e}");
    }
    let text = "[[object]]\nplane = { size = 1 }\n[object.trim]\ncircles = [[0.5, 0.5, 0.2]]\n";
    let dir = fixture("trim-plane", &[("scene.toml", text)]);
    let e = crate::load(&dir.join("scene.toml")).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(e.contains("`trim` needs an object with patches"), "{e}");
    let text = "[[object]]\npatches = [[[0, 0, 0]]]\n";
    let dir = fixture("trim-short", &[("scene.toml", text)]);
    let e = crate::load(&dir.join("scene.toml")).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(e.contains("1 control points, not 16"), "{e}");
}

#[test]
fn variants_replace_materials_by_name_and_objects_are_parts() {
    let text = "[[material]]\nname = \"body\"\ndiffuse = [0.8, 0.1, 0.1]\n\
                [[object]]\nname = \"floor\"\nplane = { size = 2 }\nmaterial = \"body\"\n\
                [[object]]\nplane = { size = 1, center = [0, 1, 0] }\n\
                [[variant]]\nname = \"blue\"\n[[variant.material]]\nname = \"body\"\nkind = \"car_paint\"\ndiffuse = [0.1, 0.2, 0.8]\n\
                [[variant]]\nname = \"plain\"\n";
    let dir = fixture("variants", &[("scene.toml", text)]);
    let l = crate::load(&dir.join("scene.toml")).expect("scene with variants loads");
    let s = &l.scene;
    assert_eq!(s.shading.variants.len(), 2);
    assert_eq!((s.shading.variants[0].name.as_str(), s.shading.variants[0].materials.len()), ("blue", 1));
    assert_eq!(s.shading.variants[0].materials[0].0, 1, "replaces `body`, material 1");
    let mut m = s.shading.materials.clone();
    s.shading.variants[0].apply(&mut m);
    assert_eq!(m[1].bsdf.diffuse(), DVec3::new(0.1, 0.2, 0.8));
    assert!(matches!(m[1].bsdf, Bsdf::CarPaint { .. }));
    assert!(s.shading.variants[1].materials.is_empty());
    let parts: Vec<_> = s.parts.iter().map(|p| (p.name.as_str(), p.triangles.clone())).collect();
    let one = |r: std::ops::Range<u32>| std::iter::once(r).collect::<Vec<_>>();
    assert_eq!(parts, [("floor", one(0..2)), ("plane", one(2..4))]);
    let bad = "[[variant]]\nname = \"x\"\n[[variant.material]]\nname = \"chrome\"\n";
    let dir = fixture("variants-bad", &[("scene.toml", bad)]);
    let e = crate::load(&dir.join("scene.toml")).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(e.contains("scene.toml:4") && e.contains("`chrome`, which the scene does not define"), "{e}");
}

#[test]
fn iges_objects_are_exact_unless_the_scene_asks_for_bicubics() {
    let knob = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/occ/knob.igs"))
        .expect("the knob model");
    let exact = fixture("iges-exact", &[("knob.igs", &knob), ("scene.toml", "[[object]]\nfile = \"knob.igs\"\n")]);
    let s = load_scene(&exact).expect("loads").scene;
    assert_eq!(s.patches.len(), 32);
    assert!(s.patches.iter().all(|p| p.patch.is_rational()), "the knob's surfaces are rational");
    let scene = "[[object]]\nfile = \"knob.igs\"\nbicubic = 1e-4\n";
    let fitted = fixture("iges-bicubic", &[("knob.igs", &knob), ("scene.toml", scene)]);
    let s = load_scene(&fitted).expect("loads").scene;
    assert!(s.patches.len() > 32 && s.patches.iter().all(|p| p.patch.as_bicubic().is_some()), "{}", s.patches.len());
    let e = error("bicubic-obj", "[[object]]\nfile = \"patch.txt\"\nbicubic = 1e-4\n");
    assert!(e.contains("scene.toml:3: `bicubic` applies to IGES objects only"), "{e}");
    let e = error("bicubic-neg", "[[object]]\nfile = \"knob.igs\"\nbicubic = -1\n");
    assert!(e.contains("`bicubic` must be a positive tolerance"), "{e}");
}

#[test]
fn an_iges_object_given_a_material_brings_none_of_its_own() {
    let knob = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models/occ/knob.igs"))
        .expect("the knob model");
    let names = |scene: &str, test: &str| {
        let dir = fixture(test, &[("knob.igs", &knob), ("scene.toml", scene)]);
        let s = load_scene(&dir).expect("loads").scene;
        assert!(s.patches.iter().all(|p| (s.shading.material_index(p.material) as usize) < s.shading.materials.len()));
        (s.shading.materials.iter().map(|m| m.name.clone()).collect::<Vec<_>>(), s)
    };
    let (own, _) = names("[[object]]\nfile = \"knob.igs\"\n", "iges-own-materials");
    assert!(own.len() >= 2, "the scene's default and the model's own: {own:?}");
    let scene = "[[material]]\nname = \"red\"\ndiffuse = [0.8, 0.1, 0.1]\n\n\
                 [[object]]\nfile = \"knob.igs\"\nmaterial = \"red\"\n\n\
                 [[object]]\nfile = \"knob.igs\"\nmaterial = \"red\"\n";
    let (given, s) = names(scene, "iges-given-material");
    assert_eq!(given, ["default", "red"], "no unused \"default\" of each copy");
    assert!(s.patches.iter().all(|p| s.shading.materials[s.shading.material_index(p.material) as usize].name == "red"));
}

#[test]
fn a_saved_scene_reads_back_to_the_scene_as_edited() {
    use renderer::scene::ClipPlane;
    let variant = "[[variant]]\nname = \"gold\"\n[[variant.material]]\nname = \"red\"\nkind = \"mirror\"\n";
    let text = format!("{SCENE}{variant}");
    let dir = fixture("save", &[("scene.toml", &text), ("patch.txt", PATCH), ("tri.obj", OBJ), ("tri.mtl", MTL)]);
    let path = dir.join("scene.toml");
    let l = parse_scene(&text, &path).expect("loads");
    let extras = l.scene_file.clone().expect("a scene file's extras");
    let base = l.scene;
    // The variant shown and edited, the OBJ's own material edited, a light dimmed.
    let mut materials = base.shading.materials.clone();
    base.shading.variants[0].apply(&mut materials);
    materials[1].bsdf = Bsdf::Mirror { tint: DVec3::new(0.9, 0.8, 0.1) };
    materials[2].bsdf = Bsdf::Glass { ior: 1.33, tint: DVec3::ONE, thin: true };
    let mut lights = base.shading.lights.clone();
    lights[1] = Light::Point { position: DVec3::new(0.1, 5.0, 0.3), intensity: DVec3::splat(7.5) };
    let clip = [ClipPlane { point: DVec3::new(0.25, 0.0, 0.0), normal: DVec3::new(-1.0, 0.0, 0.0) }];
    let parts = [PartEdit {
        index: 1,
        name: Some("tri.obj".into()),
        visible: false,
        rotate: DVec3::new(0.0, 12.5, 0.0),
        translate: DVec3::new(0.1, 0.2, 0.3),
        material: Some(2),
    }];
    let camera = Camera::look_at(DVec3::new(1.0 / 3.0, 2.0, 9.0), DVec3::new(0.1, 0.2, 0.0), DVec3::Y, 41.5);
    let bookmarks = [
        Bookmark { name: "front".into(), camera: Camera { fov_y: 27.25, ..camera } },
        Bookmark {
            name: "top, parallel".into(),
            camera: Camera {
                orthographic: true,
                ..Camera::look_at(DVec3::new(0.1, 7.0, 0.2), DVec3::ZERO, DVec3::Z, 30.0)
            },
        },
    ];
    let state = save::State {
        source: save::Source::Scene { text: &extras.text, path: &path },
        base: &base,
        materials: &materials,
        variant: Some(0),
        lights: &lights,
        environment: None,
        clip_planes: &clip,
        camera,
        parts: &parts,
        view: (0.0, "auto"),
        bookmarks: &bookmarks,
    };
    // Into a folder of its own: the object files are named relative to it.
    std::fs::create_dir_all(dir.join("saved")).expect("dir");
    let to = dir.join("saved/again.toml");
    save::save_scene(&state, &to).expect("saves");
    let written = std::fs::read_to_string(&to).expect("reads");
    let back = parse_scene(&written, &to);
    let _ = std::fs::remove_dir_all(&dir);
    let back = back.unwrap_or_else(|e| panic!("{e}\n{written}"));
    let x = back.scene_file.expect("extras");
    assert!(written.contains("file = \"../patch.txt\""), "{written}");
    assert_eq!(back.scene.geometry, base.geometry, "the same geometry");
    let mut shown = back.scene.shading.materials.clone();
    assert_eq!(x.variant, Some(0));
    back.scene.shading.variants[0].apply(&mut shown);
    assert_eq!(shown, materials, "the variant shows the materials as edited");
    assert_eq!(back.scene.shading.materials[1], base.shading.materials[1], "the scene keeps its own red");
    assert_eq!(back.scene.shading.lights, lights);
    assert_eq!(back.scene.shading.clip_planes, clip);
    assert_eq!(back.scene.camera, Some(camera));
    assert_eq!(x.parts, parts);
    assert_eq!(x.bookmarks, bookmarks, "the bookmarks, exactly");
    // Saving what was read back gives the same file.
    let again = save::State { source: save::Source::Scene { text: &written, path: &to }, base: &back.scene, ..state };
    assert_eq!(save::scene_text(&again, &to).expect("text"), written);
}

#[test]
fn the_workbenchs_keys_are_checked_and_errors_name_their_line() {
    let obj = "[[object]]\nfile = \"patch.txt\"\n";
    let cases = [
        (
            "index",
            "[[material]]\nname = \"red\"\nindex = 0\n",
            "scene.toml:3: `index` is for `[[model_material]]` only",
        ),
        (
            "two_defaults",
            "[[material]]\nname = \"a\"\nscene_default = true\n[[material]]\nname = \"default\"\n",
            "scene.toml:5: material `default` is defined twice, or a second default",
        ),
        (
            "model_index",
            &format!("{obj}[[model_material]]\nname = \"x\"\nindex = 0\n"),
            "scene.toml:5: `index` 0: the object files brought 0 materials",
        ),
        ("model_no_index", "[[model_material]]\nname = \"x\"\n", "scene.toml:2: a `[[model_material]]` needs `index`"),
        ("variant", "active_variant = \"gold\"\n", "scene.toml:1: no `[[variant]]` is named `gold`"),
        (
            "clip",
            "[[clip]]\npoint = [0, 0, 0]\nnormal = [0, 0, 0]\n",
            "scene.toml:1: a `[[clip]]` needs a finite `point` and a finite non-zero `normal`",
        ),
        (
            "part_material",
            &format!("{obj}[[part]]\nindex = 0\nmaterial_index = 3\n"),
            "scene.toml:5: `material_index` 3: the scene has 1 materials",
        ),
        ("part_key", "[[part]]\nindex = 0\nshown = true\n", "scene.toml:3: unknown field `shown`"),
        (
            "bookmark_name",
            &format!("{obj}[[bookmark]]\nname = \" \"\neye = [0, 0, 1]\n"),
            "scene.toml:4: a bookmark needs a non-empty `name`",
        ),
        (
            "bookmark_twice",
            &format!("{obj}[[bookmark]]\nname = \"a\"\n[[bookmark]]\nname = \"a\"\n"),
            "scene.toml:6: two bookmarks are named `a`",
        ),
        (
            "bookmark_eye",
            &format!("{obj}[[bookmark]]\nname = \"a\"\neye = [0, 0, 0]\ntarget = [0, 0, 0]\n"),
            "scene.toml:3: the camera's `eye` and `target` must be finite and distinct",
        ),
        ("bookmark_key", "[[bookmark]]\nname = \"a\"\nzoom = 2\n", "scene.toml:3: unknown field `zoom`"),
    ];
    for (test, scene, want) in cases {
        let e = error(test, scene);
        assert!(e.starts_with(want), "{test}: {e}");
    }
    // A default of its own name: index 0, found by both names.
    let dir = fixture(
        "scene_default",
        &[
            (
                "scene.toml",
                "[[material]]\nname = \"ceramic\"\nscene_default = true\ndiffuse = 0.7\n[[object]]\nfile = \"patch.txt\"\nmaterial = \"ceramic\"\n",
            ),
            ("patch.txt", PATCH),
        ],
    );
    let l = load_scene(&dir).expect("loads");
    let _ = std::fs::remove_dir_all(&dir);
    let names: Vec<&str> = l.scene.shading.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!((names.as_slice(), l.scene.patches[0].material), (["ceramic"].as_slice(), 0));
}

#[test]
fn an_objects_name_names_the_parts_its_model_brings() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/models");
    for (file, path) in [("knob.igs", "occ/knob.igs"), ("bladex_root.iges", "iges/bladex_root.iges")] {
        let text = std::fs::read_to_string(root.join(path)).expect("the model");
        let parts = |scene: &str, test: &str| {
            let dir = fixture(test, &[(file, &text), ("scene.toml", scene)]);
            load_scene(&dir).expect("loads").scene.parts.iter().map(|p| p.name.clone()).collect::<Vec<_>>()
        };
        let own = parts(&format!("[[object]]\nfile = \"{file}\"\n"), "parts-own");
        let named = parts(&format!("[[object]]\nname = \"lid\"\nfile = \"{file}\"\n"), "parts-named");
        let want: Vec<String> = match own.as_slice() {
            [_] => vec!["lid".into()],
            many => many.iter().map(|p| format!("lid / {p}")).collect(),
        };
        assert_eq!(named, want, "{file}: its own parts {own:?}");
    }
}
