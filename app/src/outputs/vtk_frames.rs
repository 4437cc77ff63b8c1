//! VTK frames of a run: `frame_NNNNN.vtu` (the mesh, part 0),
//! `particles_NNNNN.vtu` (the SPG particles, part 1) and `cracks_NNNNN.vtu` (crack
//! triangles in the reference configuration, part 2) every N-th output frame (and
//! always the last one), indexed by `run.pvd` for ParaView. Over several MPI
//! ranks the mesh is `frame_NNNNN.pvtu`, one piece `frame_NNNNN_rR.vtu` per
//! rank, each written by its rank.

use solver::Simulation;
#[cfg(not(target_arch = "wasm32"))]
use solver::io::PvdWriter;
use solver::io::{Cells, Field, write_vtu};
use std::path::Path;
#[cfg(not(target_arch = "wasm32"))]
use std::path::PathBuf;

#[cfg(not(target_arch = "wasm32"))]
pub(crate) struct VtkFrames {
    dir: PathBuf,
    every: usize,
    seen: usize,
    written: usize,
    written_step: Option<u64>,
    pvd: PvdWriter,
}

#[cfg(not(target_arch = "wasm32"))]
impl VtkFrames {
    pub fn new(dir: &Path, every: usize) -> Self {
        VtkFrames {
            dir: dir.to_path_buf(),
            every,
            seen: 0,
            written: 0,
            written_step: None,
            pvd: PvdWriter::new(dir.join("run.pvd")),
        }
    }

    /// Called at every output frame; writes every `every`-th: of `whole`
    /// (rank 0, or a run on one process) and of `piece` (this rank's domain in
    /// a run over several; then the mesh is a `.pvtu` of the ranks' pieces).
    /// Every rank calls it at every frame.
    pub fn frame(&mut self, whole: Option<&Simulation>, piece: Option<&Simulation>) -> std::io::Result<()> {
        let due = self.due();
        self.seen += 1;
        if due { self.write(whole, piece) } else { Ok(()) }
    }

    /// Whether the next call to [`Self::frame`] writes.
    pub fn due(&self) -> bool {
        self.every > 0 && self.seen.is_multiple_of(self.every)
    }

    /// Writes the final state if it was not just written.
    pub fn finish(&mut self, whole: Option<&Simulation>, piece: Option<&Simulation>) -> std::io::Result<()> {
        let step = whole.or(piece).map(|s| s.state.step);
        if self.every > 0 && self.written_step != step { self.write(whole, piece) } else { Ok(()) }
    }

    fn write(&mut self, whole: Option<&Simulation>, piece: Option<&Simulation>) -> std::io::Result<()> {
        let frame = self.written;
        self.written += 1;
        self.written_step = whole.or(piece).map(|s| s.state.step);
        let plan = piece.and_then(|p| p.domain_plan());
        if let (Some(local), Some(plan)) = (piece, plan) {
            write_single(&self.dir.join(format!("frame_{frame:05}_r{}.vtu", plan.rank)), local)?;
        }
        let Some(sim) = whole else { return Ok(()) };
        let name = match plan {
            Some(plan) => {
                let name = format!("frame_{frame:05}.pvtu");
                let pieces: Vec<String> = (0..plan.size).map(|r| format!("frame_{frame:05}_r{r}.vtu")).collect();
                solver::io::write_pvtu(&self.dir.join(&name), sim.model.units, &pieces, &POINT_ARRAYS, &CELL_ARRAYS)?;
                name
            }
            None => {
                let name = format!("frame_{frame:05}.vtu");
                write_single(&self.dir.join(&name), sim)?;
                name
            }
        };
        self.pvd.add(sim.state.time, 0, &name)?;
        // Part 1: the SPG particles, with plastic strain, stress measures, damage and group (element) id.
        let parts = sim.particles();
        let pos: Vec<[f64; 3]> = parts.iter().map(|p| p.0).collect();
        let eps: Vec<f64> = parts.iter().map(|p| p.1).collect();
        let group: Vec<f64> = parts.iter().map(|p| p.2 as f64).collect();
        let m: Vec<[f64; 3]> = sim.particle_stresses().iter().map(measures).collect();
        let [vm, pr, smax] = [0, 1, 2].map(|k| m.iter().map(|v| v[k]).collect::<Vec<f64>>());
        let damage = sim.particle_damages();
        let pname = format!("particles_{frame:05}.vtu");
        write_vtu(
            &self.dir.join(&pname),
            sim.model.units,
            &pos,
            Cells::Vertices,
            &[
                Field { name: "plastic_strain", components: 1, values: &eps },
                Field { name: "von_mises", components: 1, values: &vm },
                Field { name: "pressure", components: 1, values: &pr },
                Field { name: "max_principal", components: 1, values: &smax },
                Field { name: "damage", components: 1, values: &damage },
                Field { name: "group", components: 1, values: &group },
            ],
            &[],
        )?;
        self.pvd.add(sim.state.time, 1, &pname)?;
        // Part 2: the crack surfaces (reference configuration), with the crack id.
        let (mut pts, mut tris, mut ids) = (Vec::new(), Vec::new(), Vec::new());
        for c in &sim.state.cracks {
            for t in &c.triangles {
                let base = pts.len() as u32;
                pts.extend_from_slice(t);
                tris.push([base, base + 1, base + 2]);
                ids.push(c.id as f64);
            }
        }
        let cname = format!("cracks_{frame:05}.vtu");
        write_vtu(
            &self.dir.join(&cname),
            sim.model.units,
            &pts,
            Cells::Triangles(&tris),
            &[],
            &[Field { name: "crack", components: 1, values: &ids }],
        )?;
        self.pvd.add(sim.state.time, 2, &cname)
    }
}

/// The arrays `names` (name, components) with their `values`.
fn fields<'a>(names: &[(&'static str, usize)], values: &[&'a [f64]]) -> Vec<Field<'a>> {
    names.iter().zip(values).map(|(&(name, components), &values)| Field { name, components, values }).collect()
}

/// The point arrays of a mesh frame (name, components), as [`write_single`]
/// writes them.
const POINT_ARRAYS: [(&str, usize); 2] = [("displacement", 3), ("velocity", 3)];
/// The cell arrays of a mesh frame, as [`write_single`] writes them.
const CELL_ARRAYS: [(&str, usize); 7] = [
    ("plastic_strain", 1),
    ("von_mises", 1),
    ("pressure", 1),
    ("max_principal", 1),
    ("damage", 1),
    ("kind", 1),
    ("stress", 6),
];

/// The stress measures of [`solver::Field`] (von Mises, pressure, max
/// principal) of a stress, in that order.
fn measures(s: &[f64; 6]) -> [f64; 3] {
    use solver::Field;
    [Field::VonMises, Field::Pressure, Field::MaxPrincipal].map(|f| f.of_stress(s).unwrap_or(0.0))
}

/// Writes the mesh of the current state as one `.vtu` file: displacement and
/// velocity on the nodes; on the cells stress and every cell field of
/// [`solver::Field`] under its name (the plastic strain is the Gauss points',
/// `damage` the crack criterion's element measure, `kind` 0 hexahedron, 1 SPG
/// patch, 2 cracked patch).
pub fn write_single(path: &Path, sim: &Simulation) -> std::io::Result<()> {
    let ne = sim.model.mesh.elements.len();
    let mut eps = Vec::with_capacity(ne);
    let [mut vm, mut p, mut smax] = [(); 3].map(|_| Vec::with_capacity(ne));
    let (mut damage, mut kind) = (Vec::with_capacity(ne), Vec::with_capacity(ne));
    let mut stress = Vec::with_capacity(6 * ne);
    for e in 0..ne {
        let s = sim.element_stress(e);
        eps.push(sim.element_plastic_strain(e));
        let [a, b, c] = measures(&s);
        vm.push(a);
        p.push(b);
        smax.push(c);
        damage.push(sim.element_damage(e));
        kind.push(solver::field::kind::of(sim.is_enriched(e), sim.is_cracked(e)) as f64);
        stress.extend_from_slice(&s);
    }
    let disp: Vec<f64> = sim.state.u.iter().flatten().copied().collect();
    let vel: Vec<f64> = sim.state.v.iter().flatten().copied().collect();
    let points: [&[f64]; 2] = [&disp, &vel];
    let cells: [&[f64]; 7] = [&eps, &vm, &p, &smax, &damage, &kind, &stress];
    write_vtu(
        path,
        sim.model.units,
        &sim.positions(),
        Cells::Hex(&sim.model.mesh.elements),
        &fields(&POINT_ARRAYS, &points),
        &fields(&CELL_ARRAYS, &cells),
    )
}
