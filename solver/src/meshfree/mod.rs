//! Meshfree approximation: the GMF (maximum-entropy) convex shape functions of
//! METHOD.md section 2. The SPG patches of the enrichment issue build on this.

mod gmf;
mod hull;

pub use gmf::{Gmf, GmfError, Prior, gmf};
