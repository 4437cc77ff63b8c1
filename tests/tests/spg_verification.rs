//! Verification of the SPG enrichment (METHOD.md sections 3, 4, 7).

use solver::math;
use spgcrack::commands::study::particles::relative_rms as rms;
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
    assert_eq!(sim.state.enrichment.shepard_points, 0);
    for (i, si) in s.iter().enumerate() {
        for c in 0..6 {
            assert!((si[c] - s0[c]).abs() < 1e-6 * 1e7, "particle {i}: {si:?} vs {s0:?}");
        }
    }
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
fn a_free_patch_has_exactly_six_zero_energy_modes_and_a_stable_step() {
    let stabilization = solver::scenario::EnrichmentParams::default().stabilization;
    for n in [2, 3, 4] {
        let mut sim = free_patch(n, stabilization);
        let k = tests::stiffness(&mut sim, 1e-7);
        let m = sim.state.mass.clone();
        let (zeros, _) = zero_modes(&k, &m);
        let dt_crit = 2.0 / tests::dominant_eigenvalue(&k, &m).sqrt();
        let spacing = 1.0 / n as f64;
        let c = sim.model.material.wave_speed();
        eprintln!(
            "n = {n}: {zeros} zero modes, critical dt = {:.3} s/c, step used {:.3} s/c",
            dt_crit * c / spacing,
            sim.state.dt * c / spacing
        );
        assert_eq!(zeros, 6, "n = {n}");
        assert!(sim.state.dt < 0.9 * dt_crit, "n = {n}: step {} vs critical {dt_crit}", sim.state.dt);
    }
}

#[test]
fn linear_fields_get_no_stabilization_force() {
    let a = [[1.0e-4, 0.4e-4, -0.2e-4], [-0.3e-4, -0.5e-4, 0.6e-4], [0.25e-4, 0.1e-4, 0.8e-4]];
    let forces = |stab: f64| {
        let mut sim = free_patch(3, stab);
        let dt = 1e-6;
        let nodes = sim.model.mesh.nodes.clone();
        let parts: Vec<_> = sim.particles().iter().map(|p| p.0).collect();
        let u: Vec<_> = nodes.iter().chain(parts.iter()).map(|x| math::mul_vec(&a, *x)).collect();
        let v: Vec<_> = u.iter().map(|d| math::scale(*d, 1.0 / dt)).collect();
        sim.drive(&u, &v, dt).expect("step");
        sim.state.force.clone()
    };
    let (plain, stiff) = (forces(0.0), forces(100.0));
    let scale = plain.iter().map(|f| math::norm(*f)).fold(0.0, f64::max);
    for (p, q) in plain.iter().zip(&stiff) {
        assert!(math::norm(math::sub(*p, *q)) < 1e-8 * scale, "{p:?} vs {q:?}");
    }
}

#[test]
fn a_checkerboard_velocity_decays() {
    // Default stabilization, with its damping (free_patch switches damping off).
    let text = format!(
        "name = \"patch\"\nunits = \"SI\"\n[mesh]\ngenerator = \"block\"\nsize = [1.0, 1.0, 1.0]\ncells = [1, 1, 1]\n{}\n[time]\nend_time = 1.0\n",
        material_toml(0.3, 0.0)
    );
    let loaded = solver::scenario::from_text(&text, "t".into(), None, &[]).expect("valid");
    let mut sim = simulation(&loaded, Some(1));
    sim.enrich_element(0).expect("enrich");
    // The checkerboard over the 4 x 4 x 4 lattice of particles, read from their
    // positions (at (2 i + 1) / 8 in the unit cube), not from their order.
    let pattern: Vec<f64> = sim
        .particles()
        .iter()
        .map(|(x, _, _)| if x.iter().map(|c| (4.0 * c).floor() as usize).sum::<usize>() % 2 == 0 { 1.0 } else { -1.0 })
        .collect();
    assert_eq!(pattern.len(), 64);
    assert_eq!(pattern.iter().sum::<f64>(), 0.0, "half the particles each way");
    for (p, sign) in pattern.iter().enumerate() {
        sim.state.v[8 + p] = [0.01 * sign, 0.0, 0.0];
    }
    let amplitude = |s: &solver::Simulation| (0..64).map(|p| pattern[p] * s.state.v[8 + p][0]).sum::<f64>() / 64.0;
    let a0 = amplitude(&sim);
    let mut peak_late: f64 = 0.0;
    for k in 0..3000 {
        sim.step().expect("step");
        if k > 2000 {
            peak_late = peak_late.max(amplitude(&sim).abs());
        }
    }
    eprintln!("checkerboard amplitude {a0:e} -> {peak_late:e} after 3000 steps");
    // Measured: 1e-2 -> 3.4e-5 (the damped stabilization takes the energy out).
    // At the former default stiffness (0.1) it kept 12 %.
    assert!(peak_late < 0.02 * a0, "checkerboard amplitude {a0} -> {peak_late}");
}

#[test]
fn uniform_tension_through_hexahedra_and_patches_stays_uniform() {
    // Elastic bar of 4 elements, the middle two enriched, pulled slowly.
    let boundary = [
        bc("xmin", "[\"x\"]", None, 0.0),
        bc("ymin", "[\"y\"]", None, 0.0),
        bc("zmin", "[\"z\"]", None, 0.0),
        bc("xmax", "[\"x\"]", Some(0.2), 0.03),
    ]
    .concat();
    let mat = "[material]\nyoungs_modulus = 200e9\npoisson_ratio = 0.3\ndensity = 7800.0\nyield_stress = 1e12\n";
    let text = format!(
        "name = \"mixed\"\nunits = \"SI\"\n[mesh]\ngenerator = \"block\"\nsize = [4.0, 1.0, 1.0]\ncells = [4, 1, 1]\n{mat}\n{boundary}\n[time]\nend_time = 0.06\n[enrichment]\nenabled = false\nparticles_per_axis = 3\n"
    );
    let loaded = solver::scenario::from_text(&text, "t".into(), None, &[]).expect("valid");
    let mut sim = simulation(&loaded, Some(1));
    sim.enrich_element(1).expect("enrich");
    sim.enrich_element(2).expect("enrich");
    sim.advance_to(0.06, |_| {}).expect("run");
    let reference = sim.element_stress(0)[0];
    let mut worst: f64 = 0.0;
    for e in [0, 3] {
        for q in 0..8 {
            worst = worst.max((sim.gauss_stress(e, q)[0] - reference).abs() / reference);
        }
    }
    for s in sim.particle_stresses() {
        worst = worst.max((s[0] - reference).abs() / reference);
        assert!(s[1].abs() < 0.01 * reference && s[2].abs() < 0.01 * reference, "lateral stress {s:?}");
    }
    eprintln!("mixed bar: sigma_xx = {reference:.4e} Pa, worst deviation {:.3} %", 100.0 * worst);
    assert!(reference > 1e7, "the bar is loaded: {reference}");
    assert!(worst < 0.01, "stress deviates by {:.3} % from uniform", 100.0 * worst);
}

#[test]
fn enrichment_conserves_mass_and_momentum_and_keeps_the_energy_balance() {
    let loaded = solver::scenario::load("tension_bar", &[]).expect("built-in");
    let mut sim = simulation(&loaded, None);
    let mass0 = sim.model.total_mass();
    sim.advance_to(loaded.scenario.time.end_time, |_| {}).expect("run");
    let rec = sim.state.enrichment.clone();
    let e = sim.state.energy;
    let err = (e.kinetic + e.internal - e.external) / e.external;
    let mass1 = sim.model.total_mass();
    eprintln!(
        "tension bar: {} elements enriched ({} particles) from t = {:?}; mass {mass0} -> {mass1}; momentum defect before correction {:.2e}, change after {:.2e}; energy balance {:.4} %",
        sim.enriched_elements(),
        sim.particle_count(),
        rec.first_time,
        rec.max_momentum_defect,
        rec.max_momentum_change,
        100.0 * err
    );
    assert!(sim.enriched_elements() > 0, "the bar should be enriched");
    assert!(((mass1 - mass0) / mass0).abs() < 1e-12, "mass {mass0} -> {mass1}");
    assert!(rec.max_momentum_change < 1e-6, "momentum change {}", rec.max_momentum_change);
    assert!(err.abs() < 0.01, "energy balance error {err}");
}

#[test]
fn notched_plate_enriches_at_both_notch_tips() {
    let loaded = solver::scenario::load("notched_plate", &[]).expect("built-in");
    let mut sim = simulation(&loaded, None);
    sim.advance_to(0.07, |_| {}).expect("run");
    // Notch tips: grid nodes (6, 18) and (17, 16) of the 23 x 34 grid, at any z.
    let (dx, dy) = (135.0 / 23.0, 200.0 / 34.0);
    let tips = [[6.0 * dx, 18.0 * dy], [17.0 * dx, 16.0 * dy]];
    let parts = sim.particles();
    for tip in tips {
        let near = parts.iter().filter(|(x, _, _)| (x[0] - tip[0]).abs() < dx && (x[1] - tip[1]).abs() < dy).count();
        assert!(near > 0, "no particles within an element of the notch tip {tip:?}");
    }
    // Enrichment gathers at the notches: most particles within 4 element rows of a tip.
    let near = parts.iter().filter(|(x, _, _)| tips.iter().any(|t| (x[1] - t[1]).abs() < 4.0 * dy)).count();
    let fraction = near as f64 / parts.len() as f64;
    eprintln!("plate: {:.1} % of the particles within 4 rows of a notch tip", 100.0 * fraction);
    assert!(fraction > 0.8, "only {:.1} % of the particles near the notches", 100.0 * fraction);
    let first = sim.state.enrichment.first_time.expect("enriched");
    eprintln!(
        "plate: first enrichment at {:.1} ms, {} enriched elements and {} particles at 70 ms",
        1e3 * first,
        sim.enriched_elements(),
        sim.particle_count()
    );
    assert!(first > 0.01 && first < 0.07);
}

/// Reaction force at x = 4 of a bar clamped at both ends, pulled quasi-statically
/// (into plastic flow unless `elastic`), sampled at 40 times.
fn clamped_bar_forces(cells: [usize; 3], particles: Option<usize>, elastic: bool) -> Vec<f64> {
    let boundary = [
        bc("xmin", "[\"x\", \"y\", \"z\"]", None, 0.0),
        bc("xmax", "[\"y\", \"z\"]", None, 0.0),
        bc("xmax", "[\"x\"]", Some(2.0), 0.01),
    ]
    .concat();
    let n = particles.unwrap_or(4);
    let text = format!(
        "name = \"bar\"\nunits = \"SI\"\n[mesh]\ngenerator = \"block\"\nsize = [4.0, 1.0, 1.0]\ncells = {cells:?}\n{}\n{boundary}\n[time]\nend_time = 0.02\n[enrichment]\nenabled = false\nparticles_per_axis = {n}\n",
        material_toml(0.3, 2e9)
            .replace("yield_stress = 250e6", if elastic { "yield_stress = 1e12" } else { "yield_stress = 250e6" })
    );
    let loaded = solver::scenario::from_text(&text, "t".into(), None, &[]).expect("valid");
    let mut sim = simulation(&loaded, None);
    if particles.is_some() {
        for e in 0..sim.model.mesh.elements.len() {
            sim.enrich_element(e).expect("enrich");
        }
    }
    let times: Vec<f64> = (1..=40).map(|k| k as f64 * 0.0005).collect();
    sim.sample_at(&times, |s| [s.reaction("xmax").expect("set")[0]]).expect("run").concat()
}

#[test]
fn all_enriched_bars_agree_with_the_hexahedra_for_every_particle_count() {
    // A clamped bar (inhomogeneous plastic flow near the ends): the patches' force
    // history against the same mesh of hexahedra and a 4x finer one.
    let fine = clamped_bar_forces([16, 4, 4], None, false);
    let coarse = clamped_bar_forces([4, 1, 1], None, false);
    eprintln!("clamped bar: coarse hexahedra vs fine: rms {:.3} %", 100.0 * rms(&coarse, &fine));
    for n in [2, 3, 4] {
        let f = clamped_bar_forces([4, 1, 1], Some(n), false);
        let (c, r) = (rms(&f, &coarse), rms(&f, &fine));
        eprintln!("clamped bar, n = {n}: rms vs same-mesh hexahedra {:.3} %, vs fine {:.3} %", 100.0 * c, 100.0 * r);
        assert!(c < 0.01 && r < 0.015, "n = {n}: {c} / {r}");
    }
    // Elastic, with the ends' lateral contraction held: the volume change matters.
    // Integrated particle by particle the patches were stiffer than a fine mesh by
    // 0.66, 0.80 and 0.87 % (n = 2, 3, 4); with the patch's own mean dilatation
    // they are +0.30, +0.44 and +0.58 %, the coarse hexahedra +0.69 %.
    let fine = clamped_bar_forces([32, 8, 8], None, true);
    let bias = |f: &[f64]| f.iter().zip(&fine).map(|(a, b)| a - b).sum::<f64>() / f.iter().sum::<f64>();
    let hex = bias(&clamped_bar_forces([4, 1, 1], None, true));
    eprintln!("elastic clamped bar: coarse hexahedra {:+.3} % against 32 x 8 x 8", 100.0 * hex);
    for n in [2, 3, 4] {
        let b = bias(&clamped_bar_forces([4, 1, 1], Some(n), true));
        eprintln!("elastic clamped bar, n = {n}: {:+.3} % against 32 x 8 x 8", 100.0 * b);
        assert!(b.abs() < hex.abs(), "n = {n}: {b} vs the coarse hexahedra's {hex}");
    }
    // The built-in uniaxial tension bar, all elements enriched from the start.
    let bar = |n: Option<usize>| {
        let mut o = vec!["enrichment.enabled=false".to_string()];
        if let Some(n) = n {
            o.push(format!("enrichment.particles_per_axis={n}"));
        }
        let loaded = solver::scenario::load("tension_bar", &o).expect("built-in");
        let mut sim = simulation(&loaded, None);
        if n.is_some() {
            for e in 0..sim.model.mesh.elements.len() {
                sim.enrich_element(e).expect("enrich");
            }
        }
        let times: Vec<f64> = (1..=50).map(|k| k as f64 * 2e-4).collect();
        sim.sample_at(&times, |s| [s.reaction("xmax").expect("set")[0]]).expect("run").concat()
    };
    let hex = bar(None);
    for n in [2, 3, 4] {
        let d = rms(&bar(Some(n)), &hex);
        eprintln!("tension bar, n = {n}: rms vs hexahedra {:.4} %", 100.0 * d);
        // Measured: 0.072, 0.076, 0.057 %; n = 3 rang at 0.26 % with the former
        // stabilization (0.1), its fundamental period 6 % long.
        assert!(d < 0.002, "n = {n}: {d}");
    }
}

/// Natural frequencies of a free elastic bar 4 x 1 x 1 m meshed with `cells`, every
/// element enriched with `particles` per axis if given, in units of `pi c / L` (`c`
/// the P-wave speed; a slender bar's first longitudinal mode is at 0.86), ascending,
/// without the six rigid-body modes. Eigenvalues of `M^-1/2 K M^-1/2`, `K` by finite differences.
fn free_bar_frequencies(cells: [usize; 3], particles: Option<usize>) -> Vec<f64> {
    let text = format!(
        "name = \"bar\"\nunits = \"SI\"\n[mesh]\ngenerator = \"block\"\nsize = [4.0, 1.0, 1.0]\ncells = {cells:?}\n{}\n[time]\nend_time = 1.0\n[enrichment]\nenabled = false\nparticles_per_axis = {}\nstabilization_damping = 0.0\n",
        material_toml(0.3, 0.0),
        particles.unwrap_or(4)
    );
    let loaded = solver::scenario::from_text(&text, "t".into(), None, &[]).expect("valid");
    let mut sim = simulation(&loaded, Some(1));
    if particles.is_some() {
        for e in 0..sim.model.mesh.elements.len() {
            sim.enrich_element(e).expect("enrich");
        }
    }
    let k = tests::stiffness(&mut sim, 1e-7);
    let m = &sim.state.mass;
    let n = k.len();
    let a =
        (0..n).map(|i| (0..n).map(|j| 0.5 * (k[i][j] + k[j][i]) / (m[i / 3] * m[j / 3]).sqrt()).collect()).collect();
    let unit = std::f64::consts::PI * sim.model.material.wave_speed() / 4.0;
    tests::symmetric_eigenvalues(a).iter().skip(6).map(|l| l.max(0.0).sqrt() / unit).collect()
}

#[test]
fn a_free_bar_of_patches_has_its_elastic_modes_and_no_spurious_ones_below_them() {
    // The stabilization must put the particles' near-zero-energy (odd-even) modes
    // above the modes the mesh carries; with the former default (0.1) n = 2 had 16
    // of them at 0.21, below the first bending pair (0.37).
    let fmt = |f: &[f64]| f.iter().take(8).map(|v| format!("{v:.3}")).collect::<Vec<_>>().join(" ");
    let reference = free_bar_frequencies([16, 4, 4], None);
    let band = 1.1;
    let count = |f: &[f64]| f.iter().filter(|&&v| v < band).count();
    let physical = count(&reference);
    eprintln!("free bar, hexahedra 16 x 4 x 4: {} ({physical} below {band})", fmt(&reference));
    assert_eq!(physical, 7, "the reference's band");
    let off = |f: &[f64]| f.iter().zip(&reference).take(physical).map(|(a, b)| (a / b - 1.0).abs()).fold(0.0, f64::max);
    let coarse = free_bar_frequencies([4, 1, 1], None);
    eprintln!(
        "free bar, hexahedra 4 x 1 x 1: {} (worst of the first {physical} {:.1} %)",
        fmt(&coarse),
        100.0 * off(&coarse)
    );
    for n in [2, 3, 4] {
        let f = free_bar_frequencies([4, 1, 1], Some(n));
        let worst = off(&f);
        eprintln!(
            "free bar, 4 x 1 x 1 patches n = {n}: {} ({} below {band}, worst of the first {physical} {:.1} %)",
            fmt(&f),
            count(&f),
            100.0 * worst
        );
        assert_eq!(count(&f), physical, "n = {n}: modes below {band}: {}", fmt(&f));
        // The particles refine the element inside: at most half the error of the
        // same mesh of hexahedra (36 %, their torsion mode).
        assert!(worst < 0.5 * off(&coarse), "n = {n}: the elastic modes are off by {:.1} %", 100.0 * worst);
    }
}

#[test]
fn a_sharp_wave_through_an_enriched_bar_approaches_the_hexahedra_as_n_grows() {
    // Quasi-static loading cannot tell the particle counts apart (the built-in bar
    // above agrees to the hexahedra's own step sensitivity, ~0.05 %); a front one
    // element long can (`spgcrack study particles` plots this case). The
    // approximation is element-local, so a front crosses every element face through
    // the face's four corners, as in the hexahedra: more particles bring the
    // history towards the same mesh of hexahedra (and a finer one), but (reported,
    // not asserted) even n = 4 stays further from the fine mesh than the coarse
    // hexahedra do.
    use spgcrack::commands::study::particles::{BAR, FINE, sharp_wave};
    let rms = spgcrack::commands::study::particles::rms;
    let fine = sharp_wave(FINE, None, None).expect("fine hexahedra");
    let coarse = sharp_wave(BAR, None, None).expect("hexahedra");
    eprintln!("sharp wave: hexahedra 10 x 1 x 1 against 80 x 8 x 8: rms {:.2} %", 100.0 * rms(&coarse, &fine));
    let mut last: Option<(f64, f64)> = None;
    for n in [2, 3, 4] {
        let f = sharp_wave(BAR, Some(n), None).expect("patches");
        let (same, finer) = (rms(&f, &coarse), rms(&f, &fine));
        eprintln!(
            "sharp wave, n = {n}: rms against the same hexahedra {:.2} %, against 80 x 8 x 8 {:.2} %",
            100.0 * same,
            100.0 * finer
        );
        if let Some((s, r)) = last {
            assert!(same < 0.95 * s, "n = {n}: {same} against the same mesh, {s} with one particle fewer per axis");
            assert!(finer < 0.95 * r, "n = {n}: {finer} against the fine mesh, {r} with one particle fewer per axis");
        }
        last = Some((same, finer));
    }
}

#[test]
fn elongated_elements_enrich_without_shepard_fallbacks() {
    let mut bad = Vec::new();
    for size in [
        "[5.869565, 5.882353, 7.5]",
        "[1.0, 1.0, 1.28]",
        "[1.0, 1.0, 2.0]",
        "[5.87, 5.87, 5.87]",
        "[0.125, 0.125, 0.125]",
    ] {
        let text = format!(
            "name = \"one\"\nunits = \"SI\"\n[mesh]\ngenerator = \"block\"\nsize = {size}\ncells = [1, 1, 1]\n{}\n[time]\nend_time = 1.0\n",
            material_toml(0.3, 0.0)
        );
        let loaded = solver::scenario::from_text(&text, "t".into(), None, &[]).expect("valid");
        let mut sim = simulation(&loaded, Some(1));
        sim.enrich_element(0).expect("enrich");
        eprintln!("element {size}: {} Shepard points", sim.state.enrichment.shepard_points);
        if sim.state.enrichment.shepard_points > 0 {
            bad.push(size);
        }
    }
    assert!(bad.is_empty(), "Shepard fallbacks in {bad:?}");
}

/// A cut rebuilds a patch's shape functions, so each particle's stabilization
/// defect `u_N - sum Psi_J u_J` changes with no motion. The stabilization
/// takes that change as its rest defect (METHOD.md 8.2): the cut stores no
/// energy of its own. Before, every cut of the notched plate stored about 1e7 J
/// out of nothing, 0.7 % of the external work over the run.
#[test]
fn a_cut_stores_no_stabilization_energy() {
    let loaded = block_scenario([1.0; 3], [1, 1, 1], &material_toml(0.3, 0.0), "", 1.0);
    let mut sim = simulation(&loaded, Some(1));
    sim.enrich_element(0).expect("enrich");
    // A quadratic field at rest: GMF reproduces linear fields only, so the
    // particles' defects are not zero.
    let x: Vec<[f64; 3]> = sim.model.mesh.nodes.iter().copied().chain(sim.particles().iter().map(|p| p.0)).collect();
    let u: Vec<[f64; 3]> =
        x.iter().map(|p| [1e-3 * (p[0] * p[0] + p[1] * p[1]), 1e-3 * p[0] * p[2], 1e-3 * p[1] * p[1]]).collect();
    let v = vec![[0.0; 3]; u.len()];
    sim.drive(&u, &v, 1e-9).expect("drive");
    let before = sim.state.energy.internal;
    // Stored in the stabilization alone: the particles are at rest, so no stress
    // work; 0.5 k |d|^2 with k = 10 (lambda + 2 mu) V / s^2 and |d| ~ 1e-3 s^2.
    assert!(before > 1e2, "the quadratic field stores {before} J");
    let x0 = 0.45;
    let cracks =
        vec![[[x0, -0.1, -0.1], [x0, 1.1, -0.1], [x0, 1.1, 1.1]], [[x0, -0.1, -0.1], [x0, 1.1, 1.1], [x0, -0.1, 1.1]]];
    sim.set_patch_cracks(0, cracks.clone()).expect("cut");
    let after = sim.state.energy.internal;
    assert!(((after - before) / before).abs() < 1e-9, "internal energy {before} J before the cut, {after} J after");
    // Cut again with the same triangles: still the same energy, and moving the
    // body on as a whole (a rigid translation) stores none either. (A cut
    // orders the particles by side, their nodal data with them: the field is
    // taken from the state, not from `u`.)
    sim.set_patch_cracks(0, cracks).expect("cut again");
    assert!(((sim.state.energy.internal - before) / before).abs() < 1e-9);
    let shifted: Vec<[f64; 3]> = sim.state.u.iter().map(|p| [p[0] + 0.01, p[1] - 0.02, p[2] + 0.03]).collect();
    sim.drive(&shifted, &v, 1e-9).expect("drive");
    let moved = sim.state.energy.internal;
    assert!(((moved - before) / before).abs() < 1e-9, "a translation moved the energy from {before} J to {moved} J");
}

#[test]
fn a_crack_through_a_patch_cuts_its_shape_functions_and_keeps_the_mass() {
    let loaded = block_scenario([1.0; 3], [1, 1, 1], &material_toml(0.3, 0.0), "", 1.0);
    let mut sim = simulation(&loaded, Some(1));
    sim.enrich_element(0).expect("enrich");
    let mass0 = sim.model.total_mass();
    // The plane x = 0.45 across the whole element, as two triangles.
    let x = 0.45;
    let cracks =
        vec![[[x, -0.1, -0.1], [x, 1.1, -0.1], [x, 1.1, 1.1]], [[x, -0.1, -0.1], [x, 1.1, 1.1], [x, -0.1, 1.1]]];
    sim.set_patch_cracks(0, cracks).expect("rebuild");
    let mass1 = sim.model.total_mass();
    assert!(((mass1 - mass0) / mass0).abs() < 1e-12, "mass {mass0} -> {mass1}");
    let side = |x0: f64| x0 < x;
    let nodes: Vec<[f64; 3]> =
        sim.model.mesh.nodes.iter().copied().chain(sim.particles().iter().map(|p| p.0)).collect();
    let mut checked = 0;
    for p in 0..64 {
        let xp = nodes[8 + p];
        for (node, psi) in sim.patch_shape_functions(0, p).expect("patch") {
            assert_eq!(
                side(nodes[node as usize][0]),
                side(xp[0]),
                "particle {p} sees node {node} across the crack (Psi = {psi})"
            );
            checked += 1;
        }
    }
    assert!(checked > 64);
    // Still a partition of unity on each side.
    for p in 0..64 {
        let sum: f64 = sim.patch_shape_functions(0, p).expect("patch").iter().map(|(_, v)| v).sum();
        assert!((sum - 1.0).abs() < 1e-12, "particle {p}: sum Psi = {sum}");
    }
}
