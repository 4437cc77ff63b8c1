//! The Rerun command-line flags: parsed on every build, so a build without the
//! `rerun` feature can say so instead of not knowing the flag.

use std::path::PathBuf;

/// The Rerun flags (in the style of `rerun::clap::RerunArgs`).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct RerunArgs {
    /// Write a Rerun recording to this file (.rrd).
    #[arg(long, value_name = "FILE.rrd")]
    pub rerun_save: Option<PathBuf>,
    /// Stream live to a running Rerun viewer [default address: rerun+http://127.0.0.1:9876/proxy].
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "")]
    pub rerun_connect: Option<String>,
    /// Start a Rerun viewer (the `rerun` binary on PATH) and stream to it.
    #[arg(long)]
    pub rerun_spawn: bool,
}

impl RerunArgs {
    /// Whether any Rerun output is asked for.
    pub fn any(&self) -> bool {
        self.rerun_save.is_some() || self.rerun_connect.is_some() || self.rerun_spawn
    }
}
