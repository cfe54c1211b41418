//! `freeform worker`: a render worker speaking the session protocol on stdin and stdout
//! (`renderer::session::protocol`). A session starts it, locally or as
//! `ssh HOST freeform worker`; it is not meant to be run by hand.
//!
//! Test-only flags, hidden from `--help`, inject faults so that the session's handling of them
//! can be tested end to end (`workbench/tests/session.rs`): `--die-after-tiles N` (exit after N
//! tile results), `--garbage-after-tiles N` (a malformed frame instead of result N + 1),
//! `--stall-after-tiles N` (stay alive but silent) and `--protocol-version V` (announce another
//! version).

use anyhow::Context;
use clap::Args;
use renderer::session::PROTOCOL_VERSION;
use renderer::session::serve::{Faults, ServeOptions, serve};

#[derive(Args, Debug, Clone)]
pub struct WorkerArgs {
    /// Threads to trace on (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Test-only fault injection: exit after sending N tile results.
    #[arg(long, hide = true)]
    pub die_after_tiles: Option<u64>,
    /// Test-only fault injection: send a malformed message after N tile results.
    #[arg(long, hide = true)]
    pub garbage_after_tiles: Option<u64>,
    /// Test-only fault injection: stop answering after N tile results.
    #[arg(long, hide = true)]
    pub stall_after_tiles: Option<u64>,
    /// Test-only: announce this protocol version instead of the real one.
    #[arg(long, hide = true)]
    pub protocol_version: Option<u32>,
}

pub fn run(a: &WorkerArgs) -> anyhow::Result<()> {
    let opts = ServeOptions {
        threads: a.threads.unwrap_or_else(rayon::current_num_threads).max(1),
        protocol_version: a.protocol_version.unwrap_or(PROTOCOL_VERSION),
        faults: Faults {
            die_after_tiles: a.die_after_tiles,
            garbage_after_tiles: a.garbage_after_tiles,
            stall_after_tiles: a.stall_after_tiles,
        },
    };
    let input = std::io::stdin().lock();
    serve(input, std::io::stdout(), &opts).context("worker")
}
