//! Verification of the finite element half (METHOD.md section 7): patch test, wave
//! speed, uniaxial elasto-plastic curve, objectivity, locking, energy balance. Each
//! compares with an independent expectation (closed form or conservation law).

use solver::math::{self, Mat3};
use solver::mesh::BlockParams;
use solver::{Model, Simulation};
use tests::{Lcg, bc, block_scenario, material_toml, simulation};

/// Hypo-elastic stress after one step of a homogeneous deformation `F = I + A` from
/// rest, computed from its definition: `L dt = A (I + A/2)^-1`, `sigma = lambda tr(D) I + 2 mu D`.
fn one_step_stress(a: &Mat3, e: f64, nu: f64) -> [f64; 6] {
    let mut half = math::IDENTITY;
    for i in 0..3 {
        for j in 0..3 {
            half[i][j] += 0.5 * a[i][j];
        }
    }
    let ldt = math::mul(a, &math::inverse(&half).expect("invertible").0);
    let d = math::mat_to_sym(&ldt);
    let (lambda, mu) = (e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)), e / (2.0 * (1.0 + nu)));
    let tr = d[0] + d[1] + d[2];
    [0, 1, 2, 3, 4, 5].map(|c| if c < 3 { lambda * tr + 2.0 * mu * d[c] } else { 2.0 * mu * d[c] })
}

#[test]
fn patch_test_linear_field_on_irregular_mesh_gives_constant_stress() {
    let loaded = block_scenario([1.0; 3], [3, 3, 3], &material_toml(0.3, 0.0), "", 1.0);
    let mut mesh = BlockParams { size: [1.0; 3], cells: [3, 3, 3], origin: [0.0; 3] }.build();
    // Move interior nodes by up to 0.15 element sizes: an irregular mesh.
    let mut rng = Lcg(7);
    for p in &mut mesh.nodes {
        let interior = p.iter().all(|c| *c > 1e-9 && *c < 1.0 - 1e-9);
        if interior {
            for c in p.iter_mut() {
                *c += 0.05 * rng.uniform();
            }
        }
    }
    let model = Model::from_mesh(mesh, &loaded.scenario).expect("valid mesh");
    let mut sim = Simulation::from_model(model, solver::RunParams::new(&loaded.scenario), Some(1)).expect("simulation");
    let a = [[1.0e-4, 0.4e-4, -0.2e-4], [-0.3e-4, -0.5e-4, 0.6e-4], [0.25e-4, 0.1e-4, 0.8e-4]];
    let dt = 1e-6;
    let u: Vec<_> = sim.model.mesh.nodes.iter().map(|x| math::mul_vec(&a, *x)).collect();
    let v: Vec<_> = u.iter().map(|d| math::scale(*d, 1.0 / dt)).collect();
    sim.drive(&u, &v, dt).expect("step");
    let expect = one_step_stress(&a, 200e9, 0.3);
    let scale = expect.iter().fold(0.0f64, |m, s| m.max(s.abs()));
    let mut worst: f64 = 0.0;
    for e in 0..sim.model.mesh.elements.len() {
        for q in 0..8 {
            let s = sim.gauss_stress(e, q);
            for c in 0..6 {
                worst = worst.max((s[c] - expect[c]).abs() / scale);
            }
        }
    }
    eprintln!("patch test: worst relative stress deviation {worst:e}");
    assert!(worst < 1e-10, "stress deviates from the exact constant by {worst:e} (relative)");
    // Interior nodes are in equilibrium: their internal force vanishes.
    let typical = scale * (1.0f64 / 3.0).powi(2);
    for (n, x) in sim.model.mesh.nodes.iter().enumerate() {
        let interior = x.iter().all(|c| *c > 1e-9 && *c < 1.0 - 1e-9);
        if interior {
            let f = math::norm(sim.state.force[n]);
            assert!(f < 1e-10 * typical, "interior node {n} has force {f:e}");
        }
    }
}

/// First time (linearly interpolated) at which the mean x-velocity of the nodes at
/// `x = station` reaches `level`.
fn arrival(history: &[(f64, f64)], level: f64) -> f64 {
    for w in history.windows(2) {
        let ((t0, v0), (t1, v1)) = (w[0], w[1]);
        if v0 < level && v1 >= level {
            return t0 + (level - v0) / (v1 - v0) * (t1 - t0);
        }
    }
    panic!("the wave never reached the station");
}

#[test]
fn elastic_wave_travels_at_the_bar_speed() {
    // nu = 0: no lateral coupling, so the bar speed sqrt(E / rho) is exact.
    let v0 = 0.01;
    let loaded = block_scenario(
        [200.0, 1.0, 1.0],
        [200, 1, 1],
        &material_toml(0.0, 0.0),
        &bc("xmin", "[\"x\"]", Some(v0), 0.0),
        0.035,
    );
    let mut sim = simulation(&loaded, Some(1));
    let stations = [50.0, 150.0];
    let nodes: Vec<Vec<usize>> = stations
        .iter()
        .map(|s| (0..sim.model.mesh.nodes.len()).filter(|&n| (sim.model.mesh.nodes[n][0] - s).abs() < 1e-9).collect())
        .collect();
    let mut hist = vec![Vec::new(); 2];
    let end = loaded.scenario.time.end_time;
    sim.advance_to(end, |s| {
        for (k, ns) in nodes.iter().enumerate() {
            let mean = ns.iter().map(|&n| s.state.v[n][0]).sum::<f64>() / ns.len() as f64;
            hist[k].push((s.state.time - 0.5 * s.state.dt_prev, mean));
        }
    })
    .expect("run");
    let t1 = arrival(&hist[0], 0.5 * v0);
    let t2 = arrival(&hist[1], 0.5 * v0);
    let c = (stations[1] - stations[0]) / (t2 - t1);
    let exact = (200e9f64 / 7800.0).sqrt();
    eprintln!("wave speed {c:.2} m/s, exact {exact:.2} m/s, error {:.3} %", 100.0 * (c - exact) / exact);
    assert!(((c - exact) / exact).abs() < 0.01, "wave speed {c:.1} m/s, expected {exact:.1} m/s");
}

#[test]
fn uniaxial_elastoplastic_curve_matches_the_analytic_one() {
    let (e, h, sy) = (200e9, 20e9, 250e6);
    let boundary = [
        bc("xmin", "[\"x\"]", None, 0.0),
        bc("ymin", "[\"y\"]", None, 0.0),
        bc("zmin", "[\"z\"]", None, 0.0),
        bc("xmax", "[\"x\"]", Some(0.12), 0.02),
    ]
    .concat();
    let loaded = block_scenario([1.0; 3], [1, 1, 1], &material_toml(0.3, h), &boundary, 0.1);
    let mut sim = simulation(&loaded, Some(1));
    let xmax = sim.model.mesh.node_sets["xmax"].clone();
    let mut curve = Vec::new();
    sim.advance_to(0.1, |s| {
        let stretch = 1.0 + s.state.u[xmax[0] as usize][0];
        curve.push((stretch.ln(), s.element_stress(0), s.reaction("xmax").expect("set")[0], s.positions()));
    })
    .expect("run");
    let tangent = e * h / (e + h);
    let mut checked = 0;
    for (eps, s, reaction, x) in &curve {
        if *eps < 0.003 {
            continue;
        }
        let analytic = sy + tangent * (eps - sy / e);
        assert!(
            ((s[0] - analytic) / analytic).abs() < 0.01,
            "at log strain {eps:.4}: sigma_xx = {:.4e}, analytic {analytic:.4e}",
            s[0]
        );
        assert!(s[1].abs() < 0.01 * analytic && s[2].abs() < 0.01 * analytic, "lateral stress {s:?}");
        // The reaction is the Cauchy stress times the current cross-section.
        let area = (x[6][1] - x[0][1]) * (x[6][2] - x[0][2]);
        assert!(((reaction - s[0] * area) / reaction).abs() < 0.01, "reaction {reaction:e} vs {:e}", s[0] * area);
        checked += 1;
    }
    assert!(checked > 20, "only {checked} points past 0.3 % strain");
    // The slope of the plastic branch: least squares over every step past 0.4 %
    // (two points alone pick up the element's ringing, about 1 %).
    let branch: Vec<(f64, f64)> = curve.iter().filter(|c| c.0 > 0.004).map(|c| (c.0, c.1[0])).collect();
    let n = branch.len() as f64;
    let (me, ms) = (branch.iter().map(|p| p.0).sum::<f64>() / n, branch.iter().map(|p| p.1).sum::<f64>() / n);
    let slope = branch.iter().map(|p| (p.0 - me) * (p.1 - ms)).sum::<f64>()
        / branch.iter().map(|p| (p.0 - me).powi(2)).sum::<f64>();
    eprintln!("plastic slope {slope:.5e}, analytic {tangent:.5e}, error {:.3} %", 100.0 * (slope - tangent) / tangent);
    assert!(
        ((slope - tangent) / tangent).abs() < 0.001,
        "plastic slope {slope:.4e}, analytic E H / (E + H) = {tangent:.4e}"
    );
}

#[test]
fn the_step_stays_below_the_meshs_critical_step() {
    // Critical step of the assembled mesh (free, linear elastic) from the
    // eigenvalues of M^-1 K; the step the solver takes must stay below it for any
    // mesh and Poisson ratio, and not far below where the element bound is tight.
    // With dt = 0.9 V / A_max / c (before the per-shape factor) the single cube and
    // the bar one element thick were above it (1.23 and 1.12 times at nu = 0.3).
    for (size, cells) in [([1.0, 1.0, 1.0], [1, 1, 1]), ([4.0, 1.0, 1.0], [4, 1, 1]), ([2.0, 2.0, 1.0], [2, 2, 2])] {
        for nu in [0.3, 0.45] {
            let loaded = block_scenario(size, cells, &material_toml(nu, 0.0), "", 1.0);
            let mut sim = simulation(&loaded, Some(1));
            let k = tests::stiffness(&mut sim, 1e-7);
            let critical = 2.0 / tests::dominant_eigenvalue(&k, &sim.state.mass).sqrt();
            let ratio = sim.state.dt / critical;
            eprintln!("{cells:?} of {size:?}, nu {nu}: step {:.4e} s = {ratio:.3} of critical", sim.state.dt);
            assert!(ratio < 0.9 + 1e-9, "{cells:?}, nu {nu}: step {ratio} of critical");
            assert!(ratio > 0.6, "{cells:?}, nu {nu}: step only {ratio} of critical");
        }
    }
}

#[test]
fn a_cantilever_one_element_thick_stays_stable() {
    // Regression: 4 x 1 x 1 cubes clamped at x = 0 and pulled sideways at x = 4;
    // at the former step (0.9 V / A_max / c, above its critical step) the bending
    // grew without bound and an element inverted at 24 ms. Quasi-static, so the
    // energy balance must close and the kinetic energy stay a small part.
    let boundary = [bc("xmin", "[\"x\", \"y\", \"z\"]", None, 0.0), bc("xmax", "[\"y\"]", Some(0.05), 0.1)].concat();
    let loaded = block_scenario([4.0, 1.0, 1.0], [4, 1, 1], &material_toml(0.3, 0.0), &boundary, 0.2);
    let mut sim = simulation(&loaded, Some(1));
    sim.advance_to(0.2, |_| {}).expect("stable run");
    let e = sim.state.energy;
    eprintln!(
        "cantilever at 0.2 s: kinetic {:.3e} J, internal {:.3e} J, external {:.3e} J",
        e.kinetic, e.internal, e.external
    );
    assert!(((e.kinetic + e.internal - e.external) / e.external).abs() < 0.01, "{e:?}");
    assert!(e.kinetic < 0.05 * e.internal, "{e:?}");
}

#[test]
fn rigid_rotation_rotates_a_prestress_exactly() {
    let loaded = block_scenario([1.0, 2.0, 1.5], [2, 2, 2], &material_toml(0.3, 0.0), "", 1.0);
    let mut sim = simulation(&loaded, Some(1));
    let s0 = [100e6, -20e6, 40e6, 30e6, -10e6, 5e6];
    sim.set_uniform_stress(s0);
    let axis = [1.0, 1.0, 1.0];
    let (steps, total) = (200, std::f64::consts::FRAC_PI_2);
    let dt = 1e-5;
    let x0 = sim.model.mesh.nodes.clone();
    let place = |k: usize| -> Vec<[f64; 3]> {
        let r = math::rotation(axis, total * k as f64 / steps as f64);
        x0.iter().map(|x| math::sub(math::mul_vec(&r, *x), *x)).collect()
    };
    let mut prev = place(0);
    for k in 1..=steps {
        let u = place(k);
        let v: Vec<_> = u.iter().zip(&prev).map(|(a, b)| math::scale(math::sub(*a, *b), 1.0 / dt)).collect();
        sim.drive(&u, &v, dt).expect("step");
        prev = u;
    }
    let r = math::rotation(axis, total);
    let expect = math::mat_to_sym(&math::mul(&math::mul(&r, &math::sym_to_mat(&s0)), &math::transpose(&r)));
    for e in 0..sim.model.mesh.elements.len() {
        for q in 0..8 {
            let s = sim.gauss_stress(e, q);
            for c in 0..6 {
                assert!((s[c] - expect[c]).abs() < 1e-9 * 100e6, "element {e} point {q}: {s:?} vs {expect:?}");
            }
            assert_eq!(sim.gauss_plastic_strain(e, q), 0.0);
        }
    }
    // A rigid motion does no stress work.
    assert!(sim.state.energy.internal.abs() < 1e-9 * 100e6 * 3.0, "stress work {:e}", sim.state.energy.internal);
}

/// Pulls a bar clamped at both ends (perfect plasticity) and returns the load at
/// the end over the analytic limit load sigma_y times the current middle section.
fn clamped_bar_limit_ratio(volumetric: &str) -> f64 {
    let boundary = [
        bc("xmin", "[\"x\", \"y\", \"z\"]", None, 0.0),
        bc("xmax", "[\"y\", \"z\"]", None, 0.0),
        bc("xmax", "[\"x\"]", Some(0.5), 0.01),
    ]
    .concat();
    let text = format!(
        "name = \"clamped bar\"\nunits = \"SI\"\n[mesh]\ngenerator = \"block\"\nsize = [8.0, 1.0, 1.0]\ncells = [16, 3, 3]\n{}\n{boundary}\n[time]\nend_time = 0.3\n[element]\nvolumetric = \"{volumetric}\"\n[enrichment]\nenabled = false\n",
        material_toml(0.3, 0.0)
    );
    let loaded = solver::scenario::from_text(&text, "test".into(), None, &[]).expect("valid");
    let mut sim = simulation(&loaded, None);
    sim.advance_to(0.3, |_| {}).expect("run");
    let x = sim.positions();
    // Middle section: nodes at X = 4.
    let mid: Vec<usize> = (0..x.len()).filter(|&n| (sim.model.mesh.nodes[n][0] - 4.0).abs() < 1e-9).collect();
    let span = |k: usize| {
        let (lo, hi) =
            mid.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &n| (l.min(x[n][k]), h.max(x[n][k])));
        hi - lo
    };
    let area = span(1) * span(2);
    let load = sim.reaction("xmax").expect("set")[0];
    load / (250e6 * area)
}

#[test]
fn mean_dilatation_does_not_lock_in_plastic_flow() {
    let bbar = clamped_bar_limit_ratio("mean_dilatation");
    assert!((bbar - 1.0).abs() < 0.03, "B-bar load / limit load = {bbar:.4}");
    // The same bar with plain full integration locks: its load overshoots the limit.
    let full = clamped_bar_limit_ratio("full");
    eprintln!("clamped bar load / limit load: B-bar {bbar:.4}, full integration {full:.4}");
    assert!(full > bbar + 0.02, "full integration {full:.4} should lock above B-bar {bbar:.4}");
}

#[test]
fn energy_balance_of_the_tension_bar_closes_within_one_percent() {
    let loaded = solver::scenario::load("tension_bar", &["enrichment.enabled=false".into()]).expect("built-in");
    let mut sim = simulation(&loaded, None);
    sim.advance_to(loaded.scenario.time.end_time, |_| {}).expect("run");
    let e = sim.state.energy;
    let eps = (0..sim.model.mesh.elements.len()).map(|i| sim.element_plastic_strain(i)).fold(0.0, f64::max);
    assert!(eps > 1e-3, "the bar should flow plastically, max eps_p = {eps}");
    let err = (e.kinetic + e.internal - e.external) / e.external;
    eprintln!("tension bar energy balance error {:.3} % of external work {:.4e} J", 100.0 * err, e.external);
    assert!(err.abs() < 0.01, "energy balance error {err:e}: {e:?}");
}

#[test]
fn jointed_bars_bend_plastically_with_energy_balanced_and_no_step_slivers() {
    // Large local plastic strain and bending at the weld; the regression here was
    // an instability from a sliver step at the end of each output frame.
    let loaded = solver::scenario::load("jointed_bars", &["enrichment.enabled=false".into()]).expect("built-in");
    let mut sim = simulation(&loaded, None);
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    let interval = loaded.scenario.frame_interval();
    let end = loaded.scenario.time.end_time;
    let mut k = 1;
    while sim.state.time < end {
        sim.advance_to((k as f64 * interval).min(end), |s| {
            // The step just taken against the stable step of the configuration it started from.
            let ratio = s.state.dt_prev / s.state.dt;
            lo = lo.min(ratio);
            hi = hi.max(ratio);
        })
        .expect("run");
        k += 1;
    }
    let e = sim.state.energy;
    let err = (e.kinetic + e.internal - e.external) / e.external;
    let eps = (0..sim.model.mesh.elements.len()).map(|i| sim.element_plastic_strain(i)).fold(0.0, f64::max);
    eprintln!(
        "jointed bars: energy balance error {:.3} %, max element eps_p {eps:.4}, step ratio [{lo:.3}, {hi:.3}]",
        100.0 * err
    );
    assert!(eps > 0.01, "the joint should yield: max eps_p = {eps}");
    assert!(err.abs() < 0.01, "energy balance error {err:e}: {e:?}");
    assert!(lo > 0.5 && hi < 1.01, "steps between {lo} and {hi} of the stable step");
}
