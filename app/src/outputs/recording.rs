//! Rerun recordings: the one adapter from [`Frame`]s (the explorer's frames) to
//! Rerun archetypes, and the `--rerun-save`, `--rerun-connect`, `--rerun-spawn`
//! sinks. Native only, behind the default `rerun` feature; the solver never sees it.
//!
//! Entities: `scenario` and `info` (static text), `body/surface` (deformed boundary
//! mesh over the mesh nodes, vertex colours from the plastic-strain colormap and
//! every [`Field`] per vertex as a scalar component under its name, `von_mises`
//! etc.; triangle indices logged only when the visible surface changes),
//! `body/particles` (the same fields per particle), `cracks/<id>` (both faces),
//! `plots/reaction_force/<set>`, `plots/energy/{kinetic,internal,external}`,
//! `plots/counts/{enriched,particles,crack_triangles}`, `plots/crack/{area,tip_speed}`.
//! Timelines: `sim_time` (seconds) and `step`.

pub use crate::outputs::recording_args::RerunArgs;
use crate::render::scene::{CRACK_COLOUR, QUAD_TRIANGLES, crack_face_positions, particle_positions, visible_quads};
use crate::render::{Colormap, ViewOptions};
use solver::scenario::LoadedScenario;
use solver::{Field, Frame};
use std::path::{Path, PathBuf};

/// Application id of the recordings.
pub const APP_ID: &str = "spgcrack";

/// A recording in progress.
pub struct Recorder {
    rec: rerun::RecordingStream,
    /// For `--rerun-save`: the temporary file and the final name.
    save: Option<(PathBuf, PathBuf)>,
    /// The visible-surface key (which elements are enriched) of the last logged indices.
    surface_key: Option<Vec<bool>>,
    reaction_components: Vec<(String, usize)>,
}

fn tmp_name(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".partial");
    PathBuf::from(s)
}

fn colour(c: [u8; 3]) -> rerun::Color {
    rerun::Color::from_rgb(c[0], c[1], c[2])
}

impl Recorder {
    /// Opens the sinks `args` asks for (none: `Ok(None)`) and logs the static parts.
    pub fn start(args: &RerunArgs, loaded: &LoadedScenario, frame: &Frame) -> anyhow::Result<Option<Recorder>> {
        if !args.any() {
            return Ok(None);
        }
        let builder = rerun::RecordingStreamBuilder::new(APP_ID);
        let mut save = None;
        let rec = if let Some(path) = &args.rerun_save {
            if args.rerun_connect.is_some() || args.rerun_spawn {
                anyhow::bail!("--rerun-save writes a file; use it without --rerun-connect or --rerun-spawn");
            }
            let tmp = tmp_name(path);
            let rec = builder.save(&tmp).map_err(|e| anyhow::anyhow!("cannot write {}: {e}", tmp.display()))?;
            save = Some((tmp, path.clone()));
            rec
        } else if args.rerun_spawn {
            builder.spawn().map_err(|e| {
                anyhow::anyhow!("--rerun-spawn: cannot start the Rerun viewer ({e}); is `rerun` on PATH? (pip install rerun-sdk==0.36.3)")
            })?
        } else {
            let url = args.rerun_connect.clone().filter(|u| !u.is_empty());
            let url = url.unwrap_or_else(|| "rerun+http://127.0.0.1:9876/proxy".to_string());
            builder.connect_grpc_opts(url.clone()).map_err(|e| anyhow::anyhow!("--rerun-connect {url}: {e}"))?
        };
        let mut r = Recorder { rec, save, surface_key: None, reaction_components: Vec::new() };
        r.log_static(loaded, frame)?;
        Ok(Some(r))
    }

    fn log_static(&mut self, loaded: &LoadedScenario, frame: &Frame) -> anyhow::Result<()> {
        let rec = &self.rec;
        let sc = &loaded.scenario;
        rec.log_static("scenario", &rerun::TextDocument::from_markdown(format!("```toml\n{}\n```", loaded.text)))?;
        rec.log_static(
            "info",
            &rerun::TextDocument::new(format!(
                "{} ({}), recorded by {APP_ID} {}. Units: {}; timeline sim_time in seconds (SI).",
                sc.name,
                loaded.origin,
                crate::VERSION,
                sc.units.describe()
            )),
        )?;
        rec.log_static("/", &rerun::ViewCoordinates::RIGHT_HAND_Y_UP())?;
        let header = &frame.topology.history_header;
        let units = frame.topology.units.table();
        for (set, name) in &frame.topology.reaction_columns {
            if let Some(col) = header.iter().position(|h| h == name) {
                let axis = name.rsplit('_').next().unwrap_or("");
                rec.log_static(
                    format!("plots/reaction_force/{set}"),
                    &rerun::SeriesLines::new().with_names([format!("{set} {axis} ({})", units.force.symbol)]),
                )?;
                self.reaction_components.push((set.clone(), col));
            }
        }
        for (e, n) in [("kinetic", "kinetic energy"), ("internal", "internal energy"), ("external", "external work")] {
            let name = format!("{n} ({})", units.energy.symbol);
            rec.log_static(format!("plots/energy/{e}"), &rerun::SeriesLines::new().with_names([name]))?;
        }
        for (e, n) in
            [("enriched", "enriched elements"), ("particles", "particles"), ("crack_triangles", "crack triangles")]
        {
            rec.log_static(format!("plots/counts/{e}"), &rerun::SeriesLines::new().with_names([n]))?;
        }
        let area = format!("crack area ({})", units.area.symbol);
        rec.log_static("plots/crack/area", &rerun::SeriesLines::new().with_names([area]))?;
        let speed = format!("largest tip speed ({})", units.velocity.symbol);
        rec.log_static("plots/crack/tip_speed", &rerun::SeriesLines::new().with_names([speed]))?;
        Ok(())
    }

    /// Logs one frame at its `sim_time` and `step`.
    pub fn log(&mut self, frame: &Frame) -> anyhow::Result<()> {
        let rec = &self.rec;
        // The timeline is in seconds, whatever the scenario's time unit.
        rec.set_duration_secs("sim_time", frame.time * frame.topology.units.table().time.si);
        rec.set_time_sequence("step", frame.step as i64);
        let topo = &frame.topology;
        let options = ViewOptions::default();
        let (lo, hi) = options.colour_range(frame);
        let map = |eps: f32| colour(Colormap::Viridis.sample((eps - lo) / (hi - lo)));

        // The surface over the mesh nodes; an element field at a node is the
        // mean over the visible quads there, a nodal one the node's own.
        let nn = topo.nodes.len();
        let mut count = vec![0u32; nn];
        let mut indices = Vec::new();
        for (q, _) in visible_quads(frame) {
            for &n in q {
                count[n as usize] += 1;
            }
            for t in QUAD_TRIANGLES {
                indices.push(rerun::datatypes::UVec3D::new(q[t[0]], q[t[1]], q[t[2]]));
            }
        }
        let node_field = |field: Field| -> Vec<f64> {
            if field.nodal() {
                return (0..nn).map(|n| frame.node_value(field, n).unwrap_or(0.0) as f64).collect();
            }
            let mut sum = vec![0.0f64; nn];
            for (q, e) in visible_quads(frame) {
                for &n in q {
                    sum[n as usize] += frame.element_value(field, e as usize) as f64;
                }
            }
            sum.iter().zip(&count).map(|(s, &c)| if c > 0 { s / c as f64 } else { 0.0 }).collect()
        };
        let fields: Vec<(Field, Vec<f64>)> = Field::ALL.iter().map(|&f| (f, node_field(f))).collect();
        let strain = &fields[0].1;
        let positions: Vec<[f32; 3]> =
            topo.nodes.iter().zip(&frame.displacement).map(|(x, u)| [x[0] + u[0], x[1] + u[1], x[2] + u[2]]).collect();
        let colours: Vec<rerun::Color> = strain.iter().map(|&e| map(e as f32)).collect();
        // Every field of the views, per vertex, under its name (as in the VTK files).
        let mut values = rerun::AnyValues::default();
        for (f, v) in &fields {
            values = values.with_component::<rerun::components::Scalar>(f.name(), v.clone());
        }
        let mesh = if self.surface_key.as_deref() != Some(&frame.enriched[..]) {
            self.surface_key = Some(frame.enriched.clone());
            rerun::Mesh3D::new(positions).with_triangle_indices(indices).with_vertex_colors(colours)
        } else {
            rerun::Mesh3D::update_fields().with_vertex_positions(positions).with_vertex_colors(colours)
        };
        rec.log("body/surface", &[&mesh as &dyn rerun::AsComponents, &values])?;

        let p = &frame.particles;
        let points = rerun::Points3D::new(particle_positions(frame, 1.0))
            .with_radii(p.radius.iter().copied())
            .with_colors(p.plastic_strain.iter().map(|&e| map(e)))
            // Rerun's class ids are u16: element numbers past 65535 wrap.
            .with_class_ids(p.element.iter().map(|&e| e as u16));
        let mut values = rerun::AnyValues::default();
        for f in Field::ALL {
            let v: Vec<f64> = (0..p.reference.len()).map(|i| frame.particle_value(f, i) as f64).collect();
            values = values.with_component::<rerun::components::Scalar>(f.name(), v);
        }
        // One row per frame: the points and their fields together.
        rec.log("body/particles", &[&points as &dyn rerun::AsComponents, &values])?;
        for c in &frame.cracks {
            rec.log(
                format!("cracks/{}", c.id),
                &rerun::Mesh3D::new(crack_face_positions(c, 1.0)).with_albedo_factor(
                    rerun::datatypes::Rgba32::from_rgb(CRACK_COLOUR[0], CRACK_COLOUR[1], CRACK_COLOUR[2]),
                ),
            )?;
        }

        for (set, col) in &self.reaction_components {
            rec.log(format!("plots/reaction_force/{set}"), &rerun::Scalars::single(frame.history[*col]))?;
        }
        let h = |name: &str| frame.history_value(name).unwrap_or(f64::NAN);
        for (e, col) in [("kinetic", "kinetic_energy"), ("internal", "internal_energy"), ("external", "external_work")]
        {
            rec.log(format!("plots/energy/{e}"), &rerun::Scalars::single(h(col)))?;
        }
        rec.log("plots/counts/enriched", &rerun::Scalars::single(frame.enriched_elements() as f64))?;
        rec.log("plots/counts/particles", &rerun::Scalars::single(p.reference.len() as f64))?;
        rec.log("plots/counts/crack_triangles", &rerun::Scalars::single(frame.crack_triangles() as f64))?;
        rec.log("plots/crack/area", &rerun::Scalars::single(h("crack_area")))?;
        rec.log("plots/crack/tip_speed", &rerun::Scalars::single(h("tip_speed")))?;
        Ok(())
    }

    /// Flushes and closes the recording; a saved file gets its final name.
    pub fn finish(self) -> anyhow::Result<()> {
        self.rec.flush_blocking().map_err(|e| anyhow::anyhow!("the Rerun recording did not flush: {e}"))?;
        let Recorder { rec, save, .. } = self;
        drop(rec);
        if let Some((tmp, path)) = save {
            std::fs::rename(&tmp, &path)
                .map_err(|e| anyhow::anyhow!("cannot rename {} to {}: {e}", tmp.display(), path.display()))?;
        }
        Ok(())
    }
}
