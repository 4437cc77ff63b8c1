//! Verification of the SPG enrichment (METHOD.md sections 3, 4, 7).

use solver::math;
use tests::{bc, block_scenario, material_toml, simulation};

#[test]
fn linear_field_on_a_patch_gives_uniform_stress() {
    let loaded = block_scenario([1.0; 3], [1, 1, 1], &material_toml(0.3, 0.0), "", 1.0);
    let mut sim = simulation(&loaded, Some(1));
    sim.enrich_element(0).expect("enrich");
    assert_eq!(sim.particle_count(), 64);
    let a = [[1.0e-4, 0.4e-4, -0.2e-4], [-0.3e-4, -0.5e-4, 0.6e-4], [0.25e-4, 0.1e-4, 0.8e-4]];
    let dt = 1e-6;
    let nodes = sim.model.mesh.nodes.clone();
    let parts: Vec<_> = sim.particles().iter().map(|p| p.0).collect();
    let u: Vec<_> = nodes.iter().chain(parts.iter()).map(|x| math::mul_vec(&a, *x)).collect();
    let v: Vec<_> = u.iter().map(|d| math::scale(*d, 1.0 / dt)).collect();
    sim.drive(&u, &v, dt).expect("step");
    let s = sim.particle_stresses();
    let s0 = s[0];
    eprintln!("shepard points {}", sim.state.enrichment.shepard_points);
    for (i, si) in s.iter().enumerate() {
        for c in 0..6 {
            assert!((si[c] - s0[c]).abs() < 1e-6 * 1e7, "particle {i}: {si:?} vs {s0:?}");
        }
    }
    eprintln!("stress {s0:?} shepard {}", sim.state.enrichment.shepard_points);
    // Interior force balance: particles carry no net force in a uniform stress state.
    for (k, f) in sim.state.force.iter().enumerate().skip(8) {
        assert!(math::norm(*f) < 1e-6 * 1e7, "particle node {k} force {f:?}");
    }
}

fn free_patch(n: usize, stab: f64) -> solver::Simulation {
    let text = format!(
        "name = \"patch\"\nunits = \"SI\"\n[mesh]\ngenerator = \"block\"\nsize = [1.0, 1.0, 1.0]\ncells = [1, 1, 1]\n{}\n[time]\nend_time = 1.0\n[enrichment]\nparticles_per_axis = {n}\nstabilization = {stab}\nstabilization_damping = 0.0\n",
        material_toml(0.3, 0.0)
    );
    let loaded = solver::scenario::from_text(&text, "t".into(), None, &[]).expect("valid");
    let mut sim = simulation(&loaded, Some(1));
    sim.enrich_element(0).expect("enrich");
    sim
}

/// Dominant eigenvalue magnitude of `M^-1 K` by power iteration.
fn dominant(k: &[Vec<f64>], m: &[f64]) -> f64 {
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

/// Zero-energy modes: zero singular values of `M^-1/2 K M^-1/2`.
fn zero_modes(k: &[Vec<f64>], m: &[f64]) -> (usize, Vec<f64>) {
    let n = k.len();
    let a: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|j| k[i][j] / (m[i / 3] * m[j / 3]).sqrt()).collect()).collect();
    let ata: Vec<Vec<f64>> =
        (0..n).map(|i| (0..n).map(|j| (0..n).map(|r| a[r][i] * a[r][j]).sum()).collect()).collect();
    let e = tests::symmetric_eigenvalues(ata);
    let max = e[n - 1];
    (e.iter().filter(|x| x.abs() < 1e-12 * max).count(), e)
}

#[test]
fn debug_spectrum() {
    for n in [2, 3, 4] {
        let mut sim = free_patch(n, 0.1);
        let k = tests::stiffness(&mut sim, 1e-7);
        let m = sim.model.mass.clone();
        let (zeros, e) = zero_modes(&k, &m);
        let lmax = dominant(&k, &m);
        let dt_crit = 2.0 / lmax.sqrt();
        let s = 1.0 / n as f64;
        let c = sim.model.material.wave_speed();
        eprintln!(
            "n={n}: zeros {zeros}, sv2 {:?}, dt_crit {dt_crit:e} = {:.3} s/c, dt used {:e}",
            &e[..8],
            dt_crit * c / s,
            sim.state.dt
        );
    }
}
