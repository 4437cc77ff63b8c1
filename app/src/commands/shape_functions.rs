//! `spgcrack shape-functions`: GMF shape functions and gradients of a node set at a
//! point, for researchers inspecting the approximation (CSV or JSON).

use anyhow::{Context, bail};
use serde_json::json;
use solver::meshfree::{Prior, gmf};
use std::path::PathBuf;

/// Arguments of `spgcrack shape-functions`.
#[derive(Debug, Clone, clap::Args)]
pub struct ShapeArgs {
    /// CSV of node coordinates, one `x,y,z` per line (1D/2D: fewer columns).
    #[arg(long, value_name = "FILE.csv")]
    pub nodes: PathBuf,
    /// The evaluation point `x,y,z`.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub at: String,
    /// Prior weight: uniform, gaussian (beta = gamma / h^2) or spline (support A).
    #[arg(long, value_enum, default_value_t = PriorArg::Uniform)]
    pub prior: PriorArg,
    /// Gaussian locality gamma.
    #[arg(long, default_value_t = 3.0)]
    pub gamma: f64,
    /// Gaussian length scale h (m).
    #[arg(long, default_value_t = 1.0)]
    pub h: f64,
    /// Spline support radius (m).
    #[arg(long, default_value_t = 1.0)]
    pub support: f64,
    /// JSON instead of CSV.
    #[arg(long)]
    pub json: bool,
}

/// The GMF prior weights `--prior` offers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PriorArg {
    /// Weight 1 (the maximum-entropy functions proper).
    Uniform,
    /// `exp(-beta r^2)`, `beta = gamma / h^2`.
    Gaussian,
    /// The cubic B-spline of radius `--support`.
    Spline,
}

/// Reads `x,y,z` rows (a header line is allowed) into node positions.
fn read_nodes(path: &std::path::Path) -> anyhow::Result<Vec<[f64; 3]>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    Ok(solver::io::read_nodes_csv(&text, path)?)
}

/// Runs the command.
pub fn shape_functions(args: &ShapeArgs) -> anyhow::Result<()> {
    print!("{}", render(args)?);
    Ok(())
}

/// The command's output as text.
pub fn render(args: &ShapeArgs) -> anyhow::Result<String> {
    use std::fmt::Write as _;
    let mut out = String::new();
    let nodes = read_nodes(&args.nodes)?;
    let at: Vec<f64> = args.at.split(',').map(|v| v.trim().parse::<f64>()).collect::<Result<_, _>>().context("--at")?;
    if at.is_empty() || at.len() > 3 || at.iter().any(|x| !x.is_finite()) {
        bail!("--at takes x,y,z (1 to 3 finite numbers), got '{}'", args.at);
    }
    let x = [0, 1, 2].map(|k| at.get(k).copied().unwrap_or(0.0));
    let prior = match args.prior {
        PriorArg::Uniform => Prior::Uniform,
        PriorArg::Gaussian => {
            if !(args.gamma > 0.0 && args.h > 0.0) {
                bail!("--gamma ({}) and --h ({}) must be > 0 for the Gaussian prior", args.gamma, args.h);
            }
            Prior::Gaussian { beta: args.gamma / (args.h * args.h) }
        }
        PriorArg::Spline => {
            if !(args.support > 0.0) {
                bail!("--support must be > 0 for the spline prior, got {}", args.support);
            }
            Prior::Spline { support: args.support }
        }
    };
    let s = gmf(&nodes, x, prior)?;
    if args.json {
        let rows: Vec<_> =
            (0..nodes.len()).map(|i| json!({"node": i, "x": nodes[i], "psi": s.psi[i], "grad": s.grad[i]})).collect();
        let v = json!({"at": x, "lambda": s.lambda, "iterations": s.iterations, "shepard": s.shepard, "nodes": rows});
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
    } else {
        writeln!(out, "node,x,y,z,psi,dpsi_dx,dpsi_dy,dpsi_dz")?;
        for i in 0..nodes.len() {
            let (p, g) = (nodes[i], s.grad[i]);
            writeln!(
                out,
                "{i},{},{},{},{:.12e},{:.12e},{:.12e},{:.12e}",
                p[0], p[1], p[2], s.psi[i], g[0], g[1], g[2]
            )?;
        }
        writeln!(out, "# lambda = {:?}, iterations = {}, shepard = {}", s.lambda, s.iterations, s.shepard)?;
    }
    Ok(out)
}
