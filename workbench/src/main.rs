//! `freeform`: the command line of Freeform Workbench.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "freeform",
    version,
    about = "Direct ray tracing of freeform CAD surfaces: the workbench window (no command, or gui), render, trace, import, check, bench, worker."
)]
struct Cli {
    /// None: open the workbench window on the default scene.
    #[command(subcommand)]
    command: Option<Command>,
}

// Parsed once per run: the size of its largest variant (render's options) costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
enum Command {
    /// Open the workbench window on FILE (a model, scene or environment map) or the default scene.
    ///
    /// Example: freeform gui data/models/iges/bladex_root.iges
    Gui { file: Option<std::path::PathBuf> },
    /// Render a scene to a PNG (8-bit sRGB) or EXR (linear float) image.
    ///
    /// Example: freeform render scene.toml --width 1280 --height 960 --spp 16 --out teapot.png
    Render(workbench::render_cmd::RenderArgs),
    /// Answer ray queries exactly: one ray per input line, one answer per output line.
    ///
    /// Input lines: `ox oy oz dx dy dz` (whitespace separated, `#` starts a comment), in the
    /// scene's world coordinates (a bare model file: its own coordinates). Output lines:
    /// `t x y z patch u v` for the closest hit (`x y z` is the surface point; a triangle hit
    /// shows `tri:INDEX b1 b2` in place of `patch u v`), or `miss`. With --all, every hit
    /// along the ray in order, separated by ` ; `. With --details, each hit also gives the
    /// Newton steps and whether the subdivision fallback ran.
    ///
    /// Example: freeform trace data/models/teapot_newell_32patches_306verts.txt --rays rays.txt --out hits.txt
    Trace(workbench::trace_cmd::TraceArgs),
    /// Convert an IGES file and print the conversion report (counts, measured error, time,
    /// memory); --out also writes the converted model (.ffmodel), which loads like a model.
    ///
    /// Example: freeform import model.igs --tolerance 1e-5 --out model.ffmodel
    Import(workbench::import_cmd::ImportArgs),
    /// Measure speed against error and write DIR/report.md, DIR/results.csv and PNG plots.
    ///
    /// Example: freeform bench --out bench-out --only geometry
    Bench(workbench::bench::BenchArgs),
    /// Serve a render session on stdin and stdout (started by `freeform render --workers`,
    /// or through `--worker-cmd 'ssh HOST freeform worker'`; not for interactive use).
    Worker(workbench::worker::WorkerArgs),
    /// Check the continuity across patch edges: G0 gap, G1 normal angle, G2 curvature
    /// difference, the worst edges first; fails (exit status 1) when an edge exceeds a tolerance.
    ///
    /// Example: freeform check data/models/iges/beetle_front_hood.igs --g0 0.01 --g1 0.1deg
    Check(workbench::check_cmd::CheckArgs),
    /// Make a BTF from procedural micro-geometry (`btf make`) or show a BTF file (`btf info`).
    ///
    /// Example: freeform btf make leather --out leather.btf
    Btf(workbench::btf_cmd::BtfArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => workbench::gui::run(None),
        Some(Command::Gui { file }) => workbench::gui::run(file),
        Some(Command::Render(a)) => workbench::render_cmd::run(&a),
        Some(Command::Trace(a)) => workbench::trace_cmd::run(&a),
        Some(Command::Import(a)) => workbench::import_cmd::run(&a),
        Some(Command::Bench(a)) => workbench::bench::run(&a),
        Some(Command::Worker(a)) => workbench::worker::run(&a),
        Some(Command::Btf(a)) => workbench::btf_cmd::run(&a),
        Some(Command::Check(a)) => workbench::check_cmd::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.is::<workbench::BrokenPipe>() => ExitCode::from(141),
        Err(e) => {
            eprintln!("freeform: {e:#}");
            ExitCode::FAILURE
        }
    }
}
