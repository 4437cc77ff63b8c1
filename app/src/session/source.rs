//! Where a scenario comes from: a built-in, a file, or a mesh file run with a
//! template's parameters; the one resolver the command line and the explorer share.

use std::path::PathBuf;

/// The scenario the explorer opens with no arguments.
pub const DEFAULT_BENCHMARK: &str = "notched_plate";

/// Where a scenario comes from.
#[derive(Clone, Debug, PartialEq)]
pub struct Source {
    /// The scenario's TOML text.
    pub text: String,
    /// The file path, or `built-in NAME` (named in errors).
    pub origin: String,
    /// Folder that relative mesh paths are resolved against.
    pub base_dir: Option<PathBuf>,
    /// A mesh file's name and text, when it came without a file system (the
    /// browser's Open...): used instead of the scenario's mesh.
    pub mesh_text: Option<(String, String)>,
    /// A checkpoint file's bytes: the session continues from it (its scenario
    /// is `text`).
    pub checkpoint: Option<Vec<u8>>,
}

impl Source {
    /// A built-in scenario by name.
    pub fn builtin(name: &str) -> Option<Source> {
        let text = solver::scenario::builtin_text(name)?;
        Some(Source {
            text: text.to_string(),
            origin: format!("built-in {name}"),
            base_dir: None,
            mesh_text: None,
            checkpoint: None,
        })
    }

    /// What a command line names: a built-in scenario (`notched_plate`, also
    /// written `notched_plate.toml` when no such file exists), a scenario file,
    /// or a mesh file run with the default benchmark's parameters. The one
    /// resolver of the explorer's command line and its Open... dialog.
    pub fn resolve(name: &str) -> Result<Source, String> {
        let path = std::path::Path::new(name);
        match Source::builtin(name.trim_end_matches(".toml")) {
            Some(s) if !path.is_file() => Ok(s),
            _ => Source::from_file(path, &Source::default_benchmark()),
        }
    }

    /// The default benchmark, the notched plate: what the explorer opens with
    /// no arguments, and the parameters a bare mesh file runs with.
    pub fn default_benchmark() -> Source {
        Source::builtin(DEFAULT_BENCHMARK).expect("the default benchmark is built in")
    }

    /// A scenario file (`.toml`), a mesh file (`.inp`, `.k`, `.key`, `.dyn`) run with the
    /// parameters of `template` (material, boundary conditions on its node sets,
    /// times), or a checkpoint (`.ckpt`) to continue.
    pub fn from_file(path: &std::path::Path, template: &Source) -> Result<Source, String> {
        match extension(path).as_str() {
            "toml" => {
                let text =
                    std::fs::read_to_string(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
                Ok(Source {
                    text,
                    origin: path.display().to_string(),
                    base_dir: path.parent().map(Into::into),
                    mesh_text: None,
                    checkpoint: None,
                })
            }
            ext if solver::io::MESH_EXTENSIONS.contains(&ext) => Self::mesh_scenario(path, template),
            "ckpt" => {
                let bytes = std::fs::read(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
                Self::from_checkpoint(&path.display().to_string(), bytes)
            }
            _ => Err(format!("{}: unknown file type (allowed: {})", path.display(), allowed())),
        }
    }

    /// A file's contents without a path on disk (the browser's Open...): a
    /// scenario (`.toml`) or a mesh (`.inp`, `.k`, `.key`, `.dyn`) run with `template`'s parameters.
    pub fn from_bytes(name: &str, bytes: &[u8], template: &Source) -> Result<Source, String> {
        if extension(std::path::Path::new(name)) == "ckpt" {
            return Self::from_checkpoint(name, bytes.to_vec());
        }
        let text = String::from_utf8(bytes.to_vec()).map_err(|_| format!("{name}: not a text file (UTF-8)"))?;
        let path = std::path::Path::new(name);
        match extension(path).as_str() {
            "toml" => Ok(Source { text, origin: name.to_string(), base_dir: None, mesh_text: None, checkpoint: None }),
            ext if solver::io::MESH_EXTENSIONS.contains(&ext) => {
                let mut s = Self::mesh_scenario(path, template)?;
                s.mesh_text = Some((name.to_string(), text));
                Ok(s)
            }
            _ => Err(format!("{name}: unknown file type (allowed: {})", allowed())),
        }
    }

    /// A checkpoint's bytes (named `name` in errors): its scenario, to continue
    /// from its state.
    fn from_checkpoint(name: &str, bytes: Vec<u8>) -> Result<Source, String> {
        let c = solver::io::checkpoint::decode(&bytes).map_err(|e| format!("{name}: {e}"))?;
        Ok(Source {
            text: c.scenario_text,
            origin: c.origin,
            base_dir: c.base_dir,
            mesh_text: None,
            checkpoint: Some(bytes),
        })
    }

    /// `template` with its mesh replaced by the file at `path`.
    fn mesh_scenario(path: &std::path::Path, template: &Source) -> Result<Source, String> {
        let mut table: toml::Table = toml::from_str(&template.text).map_err(|e| e.to_string())?;
        let mut mesh = toml::Table::new();
        mesh.insert("generator".into(), "file".into());
        mesh.insert("path".into(), path.display().to_string().into());
        table.insert("mesh".into(), mesh.into());
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        table.insert("name".into(), name.into());
        Ok(Source {
            text: toml::to_string(&table).map_err(|e| e.to_string())?,
            origin: path.display().to_string(),
            base_dir: None,
            mesh_text: None,
            checkpoint: None,
        })
    }
}

fn extension(path: &std::path::Path) -> String {
    path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase()
}

/// The file types [`Source::from_file`] accepts, for messages.
fn allowed() -> String {
    let meshes: Vec<String> = solver::io::MESH_EXTENSIONS.iter().map(|e| format!(".{e}")).collect();
    format!(".toml scenarios, {} meshes, .ckpt checkpoints", meshes.join(" "))
}
