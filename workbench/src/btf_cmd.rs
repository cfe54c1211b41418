//! `freeform btf`: make a compressed BTF from a procedural micro-geometry material, and show
//! what a BTF file holds.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use clap::{Args, Subcommand};
use renderer::material::btf::compressed::MAX_COMPONENTS;
use renderer::material::btf::measure::RawBtf;
use renderer::material::btf::microgeometry::MicroGeometry;
use renderer::material::btf::{Btf, CompressSettings, MaterialKind, compress, file};

#[derive(Args, Debug, Clone)]
pub struct BtfArgs {
    #[command(subcommand)]
    pub command: BtfCommand,
}

#[derive(Subcommand, Debug, Clone)]
pub enum BtfCommand {
    /// Render a micro-geometry material for all 81 x 81 direction pairs and compress it by
    /// clustered PCA into a .btf file.
    ///
    /// Example: freeform btf make leather --out leather.btf --size 32 --clusters 32 --components 8
    Make {
        /// leather, cloth, wood, plastic (or flat, a Lambertian test case).
        material: String,
        #[arg(long)]
        out: PathBuf,
        /// Texels per side.
        #[arg(long, default_value_t = 32)]
        size: usize,
        #[arg(long, default_value_t = 32)]
        clusters: usize,
        #[arg(long, default_value_t = 8)]
        components: usize,
    },
    /// Show a .btf file's size, clusters, components, bytes and compression error.
    ///
    /// Example: freeform btf info leather.btf
    Info { file: PathBuf },
}

fn describe(b: &Btf) -> String {
    let s = &b.stats;
    format!(
        "{} x {} texels, 81 x 81 directions, {} clusters x {} components{}\n\
         compressed {:.2} MB of {:.2} MB raw RGB float (ratio {:.1}:1)\n\
         compression error: RMS {:.3e}, max {:.3e} (raw values: RMS {:.3e}; relative RMS {:.2} %)",
        b.width,
        b.height,
        b.clusters,
        b.components,
        b.source.map_or(String::new(), |k| format!(", measured from `{}`", k.name())),
        b.bytes() as f64 / 1e6,
        b.raw_bytes() as f64 / 1e6,
        b.raw_bytes() as f64 / b.bytes().max(1) as f64,
        s.rms_error,
        s.max_error,
        s.rms_value,
        100.0 * s.rms_error / s.rms_value.max(1e-300),
    )
}

pub fn run(a: &BtfArgs) -> anyhow::Result<()> {
    match &a.command {
        BtfCommand::Make { material, out, size, clusters, components } => {
            let Some(kind) = MaterialKind::parse(material) else {
                let names: Vec<&str> = MaterialKind::ALL.iter().map(|k| k.name()).collect();
                bail!("unknown material `{material}`; the materials are {}", names.join(", "));
            };
            if !(1..=64).contains(size) {
                bail!("--size must be 1 to 64 texels (the raw BTF of 64 x 64 texels is 322 MB)");
            }
            if *clusters == 0 || *components > MAX_COMPONENTS {
                bail!("--clusters must be at least 1 and --components at most {MAX_COMPONENTS}");
            }
            let t0 = Instant::now();
            let raw = RawBtf::measure(&MicroGeometry::new(kind, *size, *size));
            let measured = t0.elapsed().as_secs_f64();
            let t1 = Instant::now();
            let settings = CompressSettings { clusters: *clusters, components: *components, ..Default::default() };
            let btf = compress(&raw, &settings, Some(kind));
            let compressed = t1.elapsed().as_secs_f64();
            file::write(out, &btf)?;
            crate::print_out(&format!(
                "{}: {}\nmeasured in {measured:.2} s, compressed in {compressed:.2} s\n",
                out.display(),
                describe(&btf)
            ))?;
        }
        BtfCommand::Info { file: path } => {
            let btf = file::read(path).with_context(|| "cannot read the BTF".to_string())?;
            let bytes = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
            crate::print_out(&format!(
                "{}: BTF file version {}, {bytes} bytes\n{}\n",
                path.display(),
                file::VERSION,
                describe(&btf)
            ))?;
        }
    }
    Ok(())
}
