//! What a run is asked to do, apart from the body it runs on: the parameters
//! the step reads afresh every time, as rapier's `IntegrationParameters`. A
//! front end edits them between steps (the explorer's live thresholds); the
//! model and the state stay as they are.

use crate::scenario::{CrackParams, EnrichmentParams, Scenario};

/// The run parameters of a [`super::Simulation`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunParams {
    /// Courant number of the stable step (-).
    pub cfl: f64,
    /// Whether the patches' nodes subcycle (`time.subcycling`).
    #[serde(default)]
    pub subcycling: bool,
    /// Simulated end time (s): the one time a step is shortened to land on
    /// (METHOD.md section 6).
    pub end_time: f64,
    /// h-adaptivity and SPG parameters. `particles_per_axis` is read from
    /// [`crate::Model::particles_per_axis`]: the patch layout is fixed for a run.
    pub enrichment: EnrichmentParams,
    /// Crack initiation and growth parameters.
    pub crack: CrackParams,
    /// Largest crack-tip speed in effect (m/s): `crack.max_speed` or the
    /// Rayleigh wave speed of the material.
    pub crack_speed_limit: f64,
}

impl RunParams {
    /// The parameters a scenario sets.
    pub fn new(s: &Scenario) -> Self {
        RunParams {
            cfl: s.time.cfl,
            subcycling: s.time.subcycling,
            end_time: s.time.end_time,
            enrichment: s.enrichment.clone(),
            crack: s.crack.clone(),
            crack_speed_limit: s.crack_speed_limit(),
        }
    }
}
