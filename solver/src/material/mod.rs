//! Constitutive models. One for now: J2 elasto-plasticity with linear isotropic hardening.

mod j2;

pub use j2::{J2, MaterialParams};
