//! Scenarios: TOML files that say everything about a run (mesh, material, boundary
//! conditions, times, enrichment and crack parameters), their validation, the
//! `--set key.path=value` overrides, and the built-in benchmarks.

mod builtin;
mod overrides;
mod params;

pub use builtin::{BUILTINS, builtin_text};
pub use overrides::apply_override;
pub use params::{
    Axis, BoundaryKind, BoundarySpec, CrackParams, ElementParams, EnrichmentParams, MassRule, MeshSection, MeshSpec,
    OutputParams, PriorKind, Scenario, TimeParams,
};

use std::path::{Path, PathBuf};

/// A scenario that cannot be used: where it came from and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{origin}: {message}")]
pub struct ScenarioError {
    /// The file path, or `built-in NAME`.
    pub origin: String,
    /// What is wrong, naming the parameter, its value and the allowed range.
    pub message: String,
}

/// A scenario ready to run, with where it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedScenario {
    /// The validated parameters.
    pub scenario: Scenario,
    /// The file path, or `built-in NAME`.
    pub origin: String,
    /// Folder that relative mesh paths are resolved against (none for built-ins).
    pub base_dir: Option<PathBuf>,
    /// The scenario as TOML, overrides applied (what a recording or summary echoes).
    pub text: String,
}

/// Loads a scenario from a file path or a built-in name, applies `overrides`
/// (`key.path=value`) and validates it.
pub fn load(name_or_path: &str, overrides: &[String]) -> Result<LoadedScenario, ScenarioError> {
    let path = Path::new(name_or_path);
    let (text, origin, base_dir) = if path.is_file() {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ScenarioError { origin: path.display().to_string(), message: format!("cannot read: {e}") })?;
        (text, path.display().to_string(), path.parent().map(Path::to_path_buf))
    } else {
        let name = name_or_path.trim_end_matches(".toml");
        match builtin_text(name) {
            Some(t) => (t.to_string(), format!("built-in {name}"), None),
            None => {
                let names: Vec<&str> = BUILTINS.iter().map(|(n, _)| *n).collect();
                return Err(ScenarioError {
                    origin: name_or_path.to_string(),
                    message: format!(
                        "no such file, and no built-in scenario of that name (built-ins: {})",
                        names.join(", ")
                    ),
                });
            }
        }
    };
    from_text(&text, origin, base_dir, overrides)
}

/// Parses, overrides and validates a scenario text.
pub fn from_text(
    text: &str,
    origin: String,
    base_dir: Option<PathBuf>,
    overrides: &[String],
) -> Result<LoadedScenario, ScenarioError> {
    let fail = |message: String| ScenarioError { origin: origin.clone(), message };
    let (scenario, text) = if overrides.is_empty() {
        // Straight from the text, so parse errors carry line and column.
        let s: Scenario = toml::from_str(text).map_err(|e| fail(e.to_string()))?;
        (s, text.to_string())
    } else {
        let mut table: toml::Table = toml::from_str(text).map_err(|e| fail(e.to_string()))?;
        let typed = |t: &toml::Table| -> Result<Scenario, toml::de::Error> { toml::Value::Table(t.clone()).try_into() };
        for o in overrides {
            apply_override(&mut table, o).map_err(|m| fail(format!("--set {o}: {m}")))?;
        }
        let s = match typed(&table) {
            Ok(s) => s,
            Err(e) => return Err(fail(attribute(text, overrides, &e))),
        };
        (s, toml::to_string(&table).unwrap_or_default())
    };
    scenario.validate().map_err(fail)?;
    Ok(LoadedScenario { scenario, origin, base_dir, text })
}

/// Says where a scenario that fails to deserialize once `overrides` are applied
/// went wrong: in the file (with its line and column, when the text alone fails
/// the same way), or at the first override after which it fails.
fn attribute(text: &str, overrides: &[String], err: &toml::de::Error) -> String {
    if let Err(own) = toml::from_str::<Scenario>(text)
        && own.message() == err.message()
    {
        return own.to_string();
    }
    let Ok(mut table) = toml::from_str::<toml::Table>(text) else {
        return err.message().to_string();
    };
    for o in overrides {
        if apply_override(&mut table, o).is_err() {
            break;
        }
        let after: Result<Scenario, _> = toml::Value::Table(table.clone()).try_into();
        if let Err(e) = after
            && e.message() == err.message()
        {
            return format!("--set {o}: {}", e.message());
        }
    }
    format!("after the overrides (--set, --end-time): {}", err.message())
}
