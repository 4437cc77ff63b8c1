//! Flag groups and value parsers that several commands share, flattened into
//! each command's arguments once.

/// The scenario a command runs: a built-in's name or a `.toml` file, and
/// `--set` overrides.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ScenarioArgs {
    /// A scenario file (.toml) or the name of a built-in (see `spgcrack scenarios`).
    pub scenario: String,
    /// Override a scenario value, e.g. --set material.yield_stress=300e6 (repeatable).
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub overrides: Vec<String>,
}

/// The flags `run` and `resume` share: how far, where to, how often a VTK
/// frame, how many threads, whether to show progress.
#[derive(Debug, Clone, clap::Args)]
pub struct RunControlArgs {
    /// Simulated end time (s), overriding time.end_time.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = positive_seconds)]
    pub end_time: Option<f64>,
    /// Output folder [default: `out/SCENARIO-NAME` for `run`, `out/resumed` for `resume`].
    #[arg(long, value_name = "DIR")]
    pub out: Option<std::path::PathBuf>,
    /// Write a VTK frame every N output frames (0: none).
    #[arg(long, default_value_t = 10, value_name = "N")]
    pub vtk_every: usize,
    /// Solver threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
    /// No progress line.
    #[arg(long)]
    pub quiet: bool,
    /// Over MPI ranks: split the mesh again by cost once the most loaded rank
    /// costs more than RATIO times the mean (SPG patches and their substeps
    /// cost more than hexahedra). 0: never. Results are the same either way.
    #[arg(long, default_value_t = DEFAULT_REBALANCE, value_name = "RATIO", value_parser = rebalance_ratio)]
    pub rebalance: f64,
}

/// Default of `--rebalance`: a rank 20 % over the mean.
pub const DEFAULT_REBALANCE: f64 = 1.2;

impl Default for RunControlArgs {
    fn default() -> Self {
        RunControlArgs {
            end_time: None,
            out: None,
            vtk_every: 10,
            threads: ThreadsArg::default(),
            quiet: false,
            rebalance: DEFAULT_REBALANCE,
        }
    }
}

/// `--rebalance`'s value: 0 (never) or a finite ratio >= 1.
pub fn rebalance_ratio(v: &str) -> Result<f64, String> {
    match v.trim().parse::<f64>() {
        Ok(r) if r == 0.0 || (r >= 1.0 && r.is_finite()) => Ok(r),
        _ => Err(format!("{v:?}: give 0 (never) or a ratio of at least 1, such as 1.2")),
    }
}

/// The solver's worker threads.
#[derive(Debug, Clone, Copy, Default, clap::Args)]
pub struct ThreadsArg {
    /// Worker threads [default: all cores]. Results are identical for any count.
    #[arg(long = "threads", value_name = "N", value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
}

impl ThreadsArg {
    /// The count asked for (`None`: all cores).
    pub fn count(&self) -> Option<usize> {
        self.threads.map(usize::from)
    }
}

/// A time flag's value: a finite number of seconds > 0.
pub fn positive_seconds(v: &str) -> Result<f64, String> {
    match v.trim().parse::<f64>() {
        Ok(t) if t > 0.0 && t.is_finite() => Ok(t),
        _ => Err(format!("'{v}': must be a finite time > 0 (s)")),
    }
}

/// A time flag's value: a finite number of seconds (the range is checked later).
pub fn finite_seconds(v: &str) -> Result<f64, String> {
    match v.trim().parse::<f64>() {
        Ok(t) if t.is_finite() => Ok(t),
        _ => Err(format!("'{v}': must be a finite time (s)")),
    }
}

/// Parses `WxH` (each 16 to 8192 pixels).
pub fn parse_size(s: &str) -> Result<[u32; 2], String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| format!("--size {s}: expected WIDTHxHEIGHT, e.g. 1280x800"))?;
    let p = |v: &str| -> Result<u32, String> {
        let n: u32 = v.trim().parse().map_err(|_| format!("--size {s}: `{v}` is not a whole number"))?;
        if (16..=8192).contains(&n) { Ok(n) } else { Err(format!("--size {s}: {n} is outside 16..=8192 pixels")) }
    };
    Ok([p(w)?, p(h)?])
}
