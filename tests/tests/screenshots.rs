//! Screenshot tests, compared with golden PNGs in `tests/snapshots/` (regenerate
//! with `UPDATE_SNAPSHOTS=1`): offscreen renders of the 3D view of the notched
//! plate at rest, after enrichment and after cracking, and egui_kittest snapshots
//! of the whole explorer after a fixed number of solver steps. They need a wgpu
//! adapter: Mesa's lavapipe, which `.ci/run` installs, is enough.

use egui_kittest::SnapshotOptions;
use egui_kittest::wgpu::{WgpuTestRenderer, create_render_state, default_wgpu_setup};
use solver::{Field, Frame, Simulation};

use spgcrack::render::offscreen::Offscreen;
use spgcrack::render::scene::CRACK_COLOUR;
use spgcrack::render::{Camera, Scene, ViewOptions, ViewPreset};
use spgcrack::session::{Command, Session, Source};

const SIZE: [u32; 2] = [480, 320];

fn options() -> SnapshotOptions {
    SnapshotOptions::new()
        .output_path(concat!(env!("CARGO_MANIFEST_DIR"), "/snapshots"))
        .threshold(0.6)
        .max_failed_pixels(20)
}

/// A built-in scenario's simulation on 2 threads, run to `t` (s).
fn run(name: &str, t: f64) -> Simulation {
    let loaded = solver::scenario::load(name, &[]).expect("built-in");
    let mut sim = Simulation::new(&loaded, Some(2)).expect("builds");
    sim.advance_to(t, |_| {}).expect("runs");
    sim
}

/// The plate run to `t` (s), drawn from `view` with `options`.
fn plate_at(t: f64, view: ViewPreset, options: ViewOptions) -> (Frame, image::RgbaImage) {
    let sim = run("notched_plate", t);
    let frame = Frame::capture(&sim);
    let scene = Scene::build(&frame, &options);
    let (lo, hi) = frame.bounds();
    let camera = Camera::fit(lo, hi, view, SIZE[0] as f32 / SIZE[1] as f32);
    let mut gpu = Offscreen::new().expect("a wgpu adapter (lavapipe: apt-get install mesa-vulkan-drivers)");
    let rgba = gpu.render(&scene, &camera, SIZE).expect("renders");
    (frame, image::RgbaImage::from_raw(SIZE[0], SIZE[1], rgba).expect("size"))
}

/// Pixels close to the crack colour at any shade the lighting gives it.
fn crack_pixels(img: &image::RgbaImage) -> usize {
    let [r, g, b] = CRACK_COLOUR.map(f32::from);
    img.pixels()
        .filter(|p| {
            let s = p[0] as f32 / r;
            s > 0.3 && (p[1] as f32 - s * g).abs() < 12.0 && (p[2] as f32 - s * b).abs() < 12.0
        })
        .count()
}

/// The fraction of the picture that shows the background.
fn background_fraction(img: &image::RgbaImage) -> f64 {
    let bg = spgcrack::render::gpu::BACKGROUND.map(|c| (c * 255.0).round() as i32);
    let n = img.pixels().filter(|p| (0..3).all(|k| (p[k] as i32 - bg[k]).abs() <= 1)).count();
    n as f64 / (img.width() * img.height()) as f64
}

#[test]
fn the_plate_at_rest() {
    let (frame, img) = plate_at(0.0, ViewPreset::Front, ViewOptions::default());
    assert_eq!(frame.enriched_elements(), 0);
    assert_eq!(crack_pixels(&img), 0);
    // Face on, the camera fits the plate's front face (135 x 200, the nearer
    // one) to 90 % of the picture's height: it covers 0.9^2 * (135/200) / aspect.
    let aspect = SIZE[0] as f64 / SIZE[1] as f64;
    let body = 0.81 * (135.0 / 200.0) / aspect;
    let seen = 1.0 - background_fraction(&img);
    assert!((seen - body).abs() < 0.05 * body, "body covers {seen:.3} of the picture, expected about {body:.3}");
    egui_kittest::image_snapshot_options(&img, "plate_t0", &options());
}

#[test]
fn the_plate_after_enrichment() {
    // The step that enriches (27.996 ms; subcycled, the next one cracks).
    let (frame, img) = plate_at(0.0279, ViewPreset::Front, ViewOptions::default());
    assert!(frame.enriched_elements() > 0 && frame.cracks.is_empty(), "enriched, not yet cracked");
    egui_kittest::image_snapshot_options(&img, "plate_enriched", &options());
}

#[test]
fn the_plate_after_cracking() {
    // Particles off: the crack faces inside the open enriched elements show
    // (at 32 ms: the cracks start in the back layer, z < 7.5, since near-tied
    // candidates go by element; at 30 ms they hardly show from this side).
    let (frame, img) = plate_at(0.032, ViewPreset::Iso, ViewOptions { particles: false, ..ViewOptions::default() });
    assert!(frame.crack_triangles() > 0);
    assert!(crack_pixels(&img) > 20, "the crack faces show: {} pixels", crack_pixels(&img));
    egui_kittest::image_snapshot_options(&img, "plate_cracked", &options());
}

#[test]
fn every_field_of_the_plate_at_40_ms() {
    // One run to 40 ms (cracks growing), drawn in each field with its own map and range.
    let sim = run("notched_plate", 0.040);
    let frame = Frame::capture(&sim);
    let (lo, hi) = frame.bounds();
    let camera = Camera::fit(lo, hi, ViewPreset::Front, SIZE[0] as f32 / SIZE[1] as f32);
    let mut gpu = Offscreen::new().expect("a wgpu adapter");
    let mut pictures = Vec::new();
    for field in Field::ALL {
        let view = ViewOptions::default().with_field(field);
        let (a, b) = view.colour_range(&frame);
        println!("{:>14}: {a:.4e} to {b:.4e} {}", field.name(), field.unit(frame.topology.units));
        if field.diverging() {
            // Pressure and the largest principal stress: the map is centred on 0.
            assert_eq!(a, -b, "{}: a range symmetric about 0", field.name());
            assert_eq!(view.colour((a, b), 0.0), spgcrack::render::Colormap::CoolWarm.sample(0.5));
            assert!(b > 0.0);
        }
        let rgba = gpu.render(&Scene::build(&frame, &view), &camera, SIZE).expect("renders");
        let img = image::RgbaImage::from_raw(SIZE[0], SIZE[1], rgba).expect("size");
        egui_kittest::image_snapshot_options(&img, format!("plate_40ms_{}", field.name()), &options());
        pictures.push((field, img));
    }
    // Every field gives its own picture.
    for (i, (fa, a)) in pictures.iter().enumerate() {
        for (fb, b) in &pictures[i + 1..] {
            let differing = a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count();
            assert!(differing > 500, "{} and {} differ in {differing} pixels only", fa.name(), fb.name());
        }
    }
    // The stress measures agree with the solver's own stress of an element on the surface.
    let e = frame.topology.quad_element[0] as usize;
    let s = sim.element_stress(e);
    let vm = solver::math::von_mises(&s) as f32;
    assert!((frame.element_value(Field::VonMises, e) - vm).abs() <= 1e-5 * vm.abs().max(1.0));
    let p = (-(s[0] + s[1] + s[2]) / 3.0) as f32;
    assert!((frame.element_value(Field::Pressure, e) - p).abs() <= 1e-5 * vm.abs().max(1.0));
}

/// The whole explorer on `name`, after `frames` UI frames of `steps` solver steps each.
fn explorer_snapshot(name: &str, frames: usize, steps: u32) -> u64 {
    let source = Source::builtin(name).expect("built-in");
    let mut session = Session::new(&source, &[], Some(2)).expect("builds");
    session.apply(Command::Run);
    let mut harness = tests::explorer_harness(source, session, steps);
    for _ in 0..frames {
        harness.step();
    }
    let step = harness.state().frame().expect("a frame").step;
    harness.snapshot_options(format!("explorer_{name}"), &options());
    step
}

#[test]
fn the_explorer_on_the_plate_after_enrichment() {
    let step = explorer_snapshot("notched_plate", 12, 3);
    assert!(step >= 32, "past the first enrichment (step 31): {step}");
}

#[test]
fn the_explorer_on_the_jointed_bars() {
    explorer_snapshot("jointed_bars", 6, 10);
}

#[test]
fn the_plots_of_the_plate_to_40_ms_read_in_units() {
    // The plate's history rows every 0.5 ms to 40 ms, as the explorer records them.
    let mut sim = run("notched_plate", 0.0);
    let mut history = spgcrack::explorer::History::default();
    history.reset(&solver::history_header(&sim), sim.model.units, 0.07, 1 << 20);
    for i in 0..=80 {
        sim.advance_to(i as f64 * 5e-4, |_| {}).expect("runs");
        history.extend([solver::history_values(&sim)]);
    }
    let frame = Frame::capture(&sim);
    let area = frame.history_value("crack_area").expect("a column");
    let speed = frame.history_value("tip_speed").expect("a column");
    assert!(area > 0.0 && speed > 0.0, "cracks grow by 40 ms: {area} m^2, {speed} m/s");
    // The tip-speed bound drawn is the material's Rayleigh wave speed.
    let limit = frame.topology.crack_speed_limit;
    assert!((limit - 2829.6).abs() < 0.1, "{limit} m/s");
    let reactions = frame.topology.reaction_columns.clone();
    let mut harness = egui_kittest::Harness::builder()
        .with_size([1000.0, 210.0])
        .renderer(WgpuTestRenderer::from_render_state(create_render_state(
            default_wgpu_setup(),
            egui_wgpu::RendererOptions::PREDICTABLE,
        )))
        .build_ui(move |ui| {
            egui::CentralPanel::default_margins().show(ui, |ui| {
                spgcrack::explorer::plots::show(ui, &history, &reactions, limit, 160.0, Some(0.030));
            });
        });
    harness.run();
    harness.snapshot_options("plots_plate_40ms", &options());
}

#[test]
fn a_section_of_the_bars_at_the_joint_shows_the_field_inside_and_the_crack_through_it() {
    // The bars just after the crack runs through the bottom bar (7.2 ms), cut
    // at mid-thickness z = 0.25 m (as `spgcrack shot --clip z=0.25` does).
    let sim = run("jointed_bars", 0.0072);
    let frame = Frame::capture(&sim);
    assert!(frame.crack_triangles() > 0, "cracked by 7.2 ms");
    let clip = spgcrack::render::Clip::parse("z=0.25").expect("parses");
    let whole = ViewOptions::default().with_field(Field::VonMises);
    let cut = ViewOptions { clip: Some(clip), ..whole };
    // Looking at the joint (x from 7 to 8.5 m) from +z, face on to the cut.
    let (lo, hi) = ([7.0, -0.2, 0.0], [8.5, 1.2, 0.5]);
    let camera = Camera::fit(lo, hi, ViewPreset::Front, SIZE[0] as f32 / SIZE[1] as f32);
    let mut gpu = Offscreen::new().expect("a wgpu adapter");
    let mut render = |opt: &ViewOptions| {
        let scene = Scene::build(&frame, opt);
        let rgba = gpu.render(&scene, &camera, SIZE).expect("renders");
        (scene, image::RgbaImage::from_raw(SIZE[0], SIZE[1], rgba).expect("size"))
    };
    let (whole_scene, whole_img) = render(&whole);
    let (cut_scene, cut_img) = render(&cut);
    // What the pixels show, picked on a grid: elements with no face on the
    // body's surface (the interior), and crack faces.
    let on_surface: std::collections::HashSet<u32> = frame.topology.quad_element.iter().copied().collect();
    let seen = |scene: &Scene| {
        let picker = spgcrack::render::pick::Picker::new(scene, &camera, SIZE.map(|s| s as f32));
        let (mut interior, mut crack) = (0, 0);
        for y in (0..SIZE[1]).step_by(4) {
            for x in (0..SIZE[0]).step_by(4) {
                match picker.pick([x as f32 + 0.5, y as f32 + 0.5]) {
                    Some(spgcrack::render::Part::Element(e)) if !on_surface.contains(&e) => interior += 1,
                    Some(spgcrack::render::Part::Crack) => crack += 1,
                    _ => {}
                }
            }
        }
        (interior, crack)
    };
    let (whole_interior, _) = seen(&whole_scene);
    let (cut_interior, cut_crack) = seen(&cut_scene);
    println!("interior samples: whole {whole_interior}, cut {cut_interior}; crack samples on the cut {cut_crack}");
    assert_eq!(whole_interior, 0, "from outside no interior element shows");
    assert!(cut_interior > 200, "the cut face shows the inside: {cut_interior} samples");
    assert!(cut_crack > 0, "the crack shows through the section");
    // The interior faces are coloured by their own von Mises stress.
    let range = cut.colour_range(&frame);
    let interior_colours = cut_scene
        .triangle_part
        .iter()
        .enumerate()
        .filter(|(_, p)| matches!(p, spgcrack::render::Part::Element(e) if !on_surface.contains(e)))
        .all(|(t, p)| {
            let spgcrack::render::Part::Element(e) = p else { return false };
            let c = cut.colour(range, frame.element_value(Field::VonMises, *e as usize));
            cut_scene.triangles[3 * t].colour[..3] == c
        });
    assert!(interior_colours);
    let differing = whole_img.pixels().zip(cut_img.pixels()).filter(|(p, q)| p != q).count();
    assert!(differing > 5000, "the section changes {differing} pixels");
    egui_kittest::image_snapshot_options(&cut_img, "bars_section_z0.25", &options());
}

#[test]
fn export_gif_writes_the_kept_frames_as_an_animation() {
    // Frames of the plate every 5 ms to 30 ms, as the explorer's timeline keeps them.
    let mut sim = run("notched_plate", 0.0);
    let mut frames = Vec::new();
    for i in 0..=6 {
        sim.advance_to(i as f64 * 5e-3, |_| {}).expect("runs");
        frames.push(std::sync::Arc::new(Frame::capture(&sim)));
    }
    let (lo, hi) = frames[0].bounds();
    let camera = Camera::fit(lo, hi, ViewPreset::Front, 1.5);
    let path = std::env::temp_dir().join(format!("spgcrack-export-{}.gif", std::process::id()));
    let mut seen = Vec::new();
    let options = ViewOptions::default().with_field(Field::VonMises);
    let n = spgcrack::explorer::gif_export::export_gif(&frames, &camera, &options, [240, 160], &path, |d, t| {
        seen.push((d, t))
    })
    .expect("exports");
    assert_eq!(n, 7);
    assert_eq!(seen.first(), Some(&(0, 7)));
    assert_eq!(seen.last(), Some(&(7, 7)));
    // It decodes, with the gif crate, to seven pictures of the size asked.
    let (size, decoded) = tests::read_gif(&path);
    assert_eq!(size, (240, 160));
    let mut pictures = Vec::new();
    for (w, h, delay, rgba) in decoded {
        assert_eq!((w, h, delay), (240, 160, 10));
        pictures.push(rgba);
    }
    assert_eq!(pictures.len(), 7);
    // One colour range for the whole movie (the last frame's): the unloaded
    // plate at t = 0 is the map's bottom colour throughout, the loaded one is not.
    let differing = pictures[0].chunks(4).zip(pictures[6].chunks(4)).filter(|(a, b)| a != b).count();
    assert!(differing > 2000, "{differing} pixels changed from 0 to 30 ms");
    let _ = std::fs::remove_file(&path);
    assert!(
        spgcrack::explorer::gif_export::export_gif(&[], &camera, &options, [240, 160], &path, |_, _| {})
            .is_err_and(|e| e.contains("no frames"))
    );
}
