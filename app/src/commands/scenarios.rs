//! `spgcrack scenarios`: the built-in scenarios and their titles.

/// Prints each built-in scenario's name and title.
pub fn list() -> anyhow::Result<()> {
    for (name, text) in solver::scenario::BUILTINS {
        let title = text.lines().find_map(|l| l.strip_prefix("name = ")).unwrap_or("").trim_matches('"');
        println!("{name:16} {title}");
    }
    Ok(())
}
