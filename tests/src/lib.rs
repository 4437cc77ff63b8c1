//! Helpers shared by the end-to-end and verification tests: scenario texts for
//! small blocks, a deterministic random generator, history readers, and
//! headless Chromium for the browser tests ([`browser`]).

pub mod browser;

/// One decoded GIF picture: `(width, height, delay in 1/100 s, RGBA pixels)`.
pub type GifPicture = (u16, u16, u16, Vec<u8>);

/// An animated GIF decoded with the `gif` crate (the encoder's own): its
/// size and its pictures.
pub fn read_gif(path: &std::path::Path) -> ((u16, u16), Vec<GifPicture>) {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut decoder = options.read_info(file).expect("a gif");
    let size = (decoder.width(), decoder.height());
    let mut pictures = Vec::new();
    while let Some(f) = decoder.read_next_frame().expect("a picture") {
        pictures.push((f.width, f.height, f.delay, f.buffer.to_vec()));
    }
    (size, pictures)
}

/// The whole explorer under egui_kittest with the wgpu renderer (Mesa's
/// lavapipe is enough), 1280 x 800 points, on `session` (made from `source`)
/// stepped inline `steps` solver steps per UI frame. The explorer is built
/// without AccessKit (eframe's `accesskit` feature is off to keep the build
/// small), so kittest's check that every widget has an accessible name is off.
pub fn explorer_harness(
    source: spgcrack::session::Source,
    session: spgcrack::session::Session,
    steps: u32,
) -> egui_kittest::Harness<'static, spgcrack::explorer::Explorer> {
    use egui_kittest::wgpu::{WgpuTestRenderer, create_render_state, default_wgpu_setup};
    use spgcrack::explorer::{Driver, Explorer};
    let render_state = create_render_state(default_wgpu_setup(), egui_wgpu::RendererOptions::PREDICTABLE);
    let budget = spgcrack::session::Budget::Steps(steps);
    let driver = Driver::Inline { session: Box::new(session), budget };
    let explorer = Explorer::new(driver, source, Some(&render_state)).expect("explorer");
    egui_kittest::Harness::<Explorer>::builder()
        .with_accessibility_check(false)
        .with_size([1280.0, 800.0])
        .renderer(WgpuTestRenderer::from_render_state(render_state))
        .build_ui_state(|ui, app: &mut Explorer| app.ui(ui), explorer)
}

use solver::Simulation;
use solver::scenario::{LoadedScenario, from_text};

/// Steel-like material block of a scenario, with the given Poisson ratio and hardening.
pub fn material_toml(nu: f64, hardening: f64) -> String {
    format!(
        "[material]\nyoungs_modulus = 200e9\npoisson_ratio = {nu}\ndensity = 7800.0\nyield_stress = 250e6\nhardening_modulus = {hardening}\n"
    )
}

/// A scenario for a block `size` with `cells`, the given material and boundary
/// blocks (TOML `[[boundary]]` tables), ending at `end_time`; hexahedra only
/// (enrichment off).
pub fn block_scenario(
    size: [f64; 3],
    cells: [usize; 3],
    material: &str,
    boundary: &str,
    end_time: f64,
) -> LoadedScenario {
    let text = format!(
        "name = \"test block\"\nunits = \"SI\"\n[mesh]\ngenerator = \"block\"\nsize = {size:?}\ncells = {cells:?}\n{material}\n{boundary}\n[time]\nend_time = {end_time:e}\n[enrichment]\nenabled = false\n"
    );
    from_text(&text, "test".into(), None, &[]).unwrap_or_else(|e| panic!("test scenario invalid: {e}\n{text}"))
}

/// A `[[boundary]]` table.
pub fn bc(set: &str, comps: &str, velocity: Option<f64>, ramp: f64) -> String {
    match velocity {
        None => format!("[[boundary]]\nset = \"{set}\"\nkind = \"fixed\"\ncomponents = {comps}\n"),
        Some(v) => {
            format!("[[boundary]]\nset = \"{set}\"\ncomponents = {comps}\nvelocity = {v:e}\nramp_time = {ramp:e}\n")
        }
    }
}

/// Builds a simulation or fails the test with the error.
pub fn simulation(loaded: &LoadedScenario, threads: Option<usize>) -> Simulation {
    Simulation::new(loaded, threads).unwrap_or_else(|e| panic!("cannot build simulation: {e}"))
}

/// A small deterministic generator (64-bit LCG), uniform in [-1, 1).
pub struct Lcg(pub u64);

impl Lcg {
    /// Next value in [-1, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// Reads a CSV file written by the runner: header and rows of numbers.
pub fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    // Comment lines (the units) are skipped.
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<String> = lines.next().unwrap_or("").split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap_or_else(|_| panic!("bad number {v}"))).collect())
        .collect();
    (header, rows)
}

/// A fresh, empty folder under the target directory's temporary space.
pub fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("spgcrack-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    dir
}

/// Eigenvalues of a dense symmetric matrix, ascending, by nalgebra's
/// `SymmetricEigen` (an eigen solver independent of the solver's own code). Only
/// the lower triangle is read: the caller must pass a symmetric matrix.
pub fn symmetric_eigenvalues(a: Vec<Vec<f64>>) -> Vec<f64> {
    let n = a.len();
    if n == 0 {
        return Vec::new(); // nalgebra refuses an empty matrix
    }
    assert!(a.iter().flatten().all(|x| x.is_finite()), "symmetric_eigenvalues: the matrix has non-finite entries");
    let m = nalgebra::DMatrix::from_fn(n, n, |i, j| if i >= j { a[i][j] } else { a[j][i] });
    let mut d: Vec<f64> = m.symmetric_eigenvalues().iter().copied().collect();
    d.sort_by(|x, y| x.total_cmp(y));
    d
}

/// Dominant eigenvalue magnitude of `M^-1 K` by power iteration (`m` one mass per
/// node, three unknowns each); `2 / sqrt` of it is the critical step.
pub fn dominant_eigenvalue(k: &[Vec<f64>], m: &[f64]) -> f64 {
    let n = k.len();
    let mut x: Vec<f64> = (0..n).map(|i| 1.0 + ((i * 7919) % 13) as f64 / 13.0).collect();
    let mut lambda = 0.0;
    for _ in 0..3000 {
        let y: Vec<f64> = (0..n).map(|i| (0..n).map(|j| k[i][j] * x[j]).sum::<f64>() / m[i / 3]).collect();
        let norm = y.iter().map(|v| v * v).sum::<f64>().sqrt();
        lambda = norm / x.iter().map(|v| v * v).sum::<f64>().sqrt();
        x = y.iter().map(|v| v / norm).collect();
    }
    lambda
}

/// Stiffness of a simulation's current (stress-free, at rest) state by finite
/// differences of the internal force: column j is `f(eps e_j) / eps`, each from the
/// saved state. Stabilization damping must be off (it would see the velocity).
pub fn stiffness(sim: &mut solver::Simulation, eps: f64) -> Vec<Vec<f64>> {
    let saved = sim.state.clone();
    let n = 3 * saved.u.len();
    let dt = 1e-9;
    let mut k = vec![vec![0.0; n]; n];
    for j in 0..n {
        sim.state = saved.clone();
        let mut u = saved.u.clone();
        u[j / 3][j % 3] += eps;
        let v: Vec<[f64; 3]> = u.iter().map(|d| [d[0] / dt, d[1] / dt, d[2] / dt]).collect();
        sim.drive(&u, &v, dt).expect("drive");
        for i in 0..n {
            k[i][j] = sim.state.force[i / 3][i % 3] / eps;
        }
    }
    sim.state = saved;
    k
}

/// The Rerun SDK version the recordings are written with (the `rerun` crate's, as
/// pinned in the workspace; `recording.rs` checks Cargo.lock agrees).
pub const RERUN_VERSION: &str = "0.36.3";

/// A Python virtual environment with PyPI's `rerun-sdk` at [`RERUN_VERSION`]:
/// `$SPGCRACK_TOOLS/rerun-sdk-VERSION` (default tools folder
/// `/var/tmp/spgcrack-tools`, kept between runs), created with `python3 -m venv`
/// and pip on first use.
pub fn rerun_sdk() -> std::path::PathBuf {
    let tools: std::path::PathBuf =
        std::env::var_os("SPGCRACK_TOOLS").map_or_else(|| "/var/tmp/spgcrack-tools".into(), Into::into);
    let venv = tools.join(format!("rerun-sdk-{RERUN_VERSION}"));
    let python = venv.join("bin/python");
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let ready = venv.join(".installed");
    if !ready.exists() {
        std::fs::create_dir_all(&tools).expect("tools folder");
        let run = |cmd: &mut std::process::Command| {
            let out = cmd.output().unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
            assert!(out.status.success(), "{cmd:?} failed:\n{}", String::from_utf8_lossy(&out.stderr));
        };
        run(std::process::Command::new("python3").args(["-m", "venv"]).arg(&venv));
        run(std::process::Command::new(&python).args([
            "-m",
            "pip",
            "install",
            "--quiet",
            &format!("rerun-sdk=={RERUN_VERSION}"),
        ]));
        std::fs::write(&ready, RERUN_VERSION).expect("marker");
    }
    venv
}

/// Runs the `spgcrack` command line in-process with `args` (no program name).
pub fn cli(args: &[&str]) -> anyhow::Result<()> {
    use clap::Parser;
    let mut all = vec!["spgcrack"];
    all.extend_from_slice(args);
    spgcrack::cli::run_cli(spgcrack::cli::Cli::try_parse_from(all)?)
}

/// One line about a crack for a test's log: id, initiation, size, front, merges.
pub fn describe_crack(c: &solver::crack::Crack) -> String {
    format!(
        "crack {}: initiated {:.3} ms, {} elements, area {:.4e} m^2, {} active front segments, merged with {:?} at {:?} ms, first vertex {:?}",
        c.id,
        1e3 * c.initiation_time,
        c.elements.len(),
        c.area(),
        c.front.iter().filter(|s| s.active).count(),
        c.merged_with,
        c.merge_time.map(|t| 1e3 * t),
        c.triangles.first().map(|t| t[0])
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigenvalues_of_a_known_matrix() {
        // The n x n second-difference matrix: 2 - 2 cos(k pi / (n + 1)), k = 1..n.
        let n: usize = 40;
        let a: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| {
                        if i == j {
                            2.0
                        } else if i.abs_diff(j) == 1 {
                            -1.0
                        } else {
                            0.0
                        }
                    })
                    .collect()
            })
            .collect();
        let e = symmetric_eigenvalues(a);
        for (k, v) in e.iter().enumerate() {
            let exact = 2.0 - 2.0 * ((k + 1) as f64 * std::f64::consts::PI / (n + 1) as f64).cos();
            assert!((v - exact).abs() < 1e-12, "k = {k}: {v} vs {exact}");
        }
        // A dense one: Q diag Q^T with a Householder reflector Q.
        let w: Vec<f64> = (0..n).map(|i| ((i * 37 % 11) as f64 - 5.0) / 7.0).collect();
        let ww: f64 = w.iter().map(|x| x * x).sum();
        let lambda: Vec<f64> = (0..n).map(|i| (i as f64 - 13.5).powi(3)).collect();
        let q = |i: usize, j: usize| f64::from(u8::from(i == j)) - 2.0 * w[i] * w[j] / ww;
        let a: Vec<Vec<f64>> =
            (0..n).map(|i| (0..n).map(|j| (0..n).map(|k| q(i, k) * lambda[k] * q(j, k)).sum()).collect()).collect();
        let mut sorted = lambda.clone();
        sorted.sort_by(|x, y| x.total_cmp(y));
        for (v, exact) in symmetric_eigenvalues(a).iter().zip(&sorted) {
            assert!((v - exact).abs() < 1e-9 * 13.5f64.powi(3), "{v} vs {exact}");
        }
        // Repeated eigenvalues with a zero cluster, as a free body's rigid modes give.
        let lambda: Vec<f64> = (0..n).map(|i| if i < 6 { 0.0 } else { (1 + i / 4) as f64 }).collect();
        let a: Vec<Vec<f64>> =
            (0..n).map(|i| (0..n).map(|j| (0..n).map(|k| q(i, k) * lambda[k] * q(j, k)).sum()).collect()).collect();
        let e = symmetric_eigenvalues(a);
        let mut sorted = lambda.clone();
        sorted.sort_by(|x, y| x.total_cmp(y));
        for (v, exact) in e.iter().zip(&sorted) {
            assert!((v - exact).abs() < 1e-12 * 10.0, "{v} vs {exact}");
        }
        assert_eq!(symmetric_eigenvalues(vec![vec![-2.5]]), [-2.5]);
        assert!(symmetric_eigenvalues(Vec::new()).is_empty());
    }
}
