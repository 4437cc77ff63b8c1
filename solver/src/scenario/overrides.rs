//! `--set key.path=value`: edits a parsed scenario before it is validated. The value
//! is read as a TOML value (number, boolean, array, quoted string); anything that is
//! not valid TOML is taken as a bare string. List entries are addressed by index
//! (`boundary.0.velocity`); missing tables are created, and a misspelt key is caught
//! by validation, which lists the known ones.

/// Applies one `key.path=value` override to `table`.
pub fn apply_override(table: &mut toml::Table, spec: &str) -> Result<(), String> {
    let (path, value) = spec.split_once('=').ok_or("expected key.path=value")?;
    let keys: Vec<&str> = path.trim().split('.').collect();
    if keys.iter().any(|k| k.is_empty()) {
        return Err(format!("'{path}' is not a key path like material.yield_stress"));
    }
    let mut root = toml::Value::Table(std::mem::take(table));
    let r = set(&mut root, &keys, parse_value(value.trim()));
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    r
}

fn set(node: &mut toml::Value, keys: &[&str], value: toml::Value) -> Result<(), String> {
    let Some((key, rest)) = keys.split_first() else {
        *node = value;
        return Ok(());
    };
    match node {
        toml::Value::Table(t) => {
            let child = t.entry(key.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
            set(child, rest, value)
        }
        toml::Value::Array(items) => {
            let idx: usize = key.parse().map_err(|_| format!("a list is indexed with a number, not '{key}'"))?;
            let len = items.len();
            let item =
                items.get_mut(idx).ok_or_else(|| format!("the list has {len} entries, index {idx} is out of range"))?;
            set(item, rest, value)
        }
        _ => Err(format!("'{key}' is below a plain value, not a table")),
    }
}

fn parse_value(s: &str) -> toml::Value {
    match toml::from_str::<toml::Table>(&format!("v = {s}")) {
        Ok(mut t) => t.remove("v").unwrap_or_else(|| toml::Value::String(s.to_string())),
        Err(_) => toml::Value::String(s.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_reach_nested_tables_and_list_entries() {
        let mut t: toml::Table =
            toml::from_str("[material]\nyield_stress = 1.0\n[[boundary]]\nset = 'a'\nvelocity = 1.0\n")
                .expect("valid toml");
        apply_override(&mut t, "material.yield_stress=3e8").expect("ok");
        apply_override(&mut t, "boundary.0.velocity=-2.5").expect("ok");
        apply_override(&mut t, "mesh.generator=block").expect("ok");
        assert_eq!(t["material"]["yield_stress"].as_float(), Some(3e8));
        assert_eq!(t["boundary"][0]["velocity"].as_float(), Some(-2.5));
        assert_eq!(t["mesh"]["generator"].as_str(), Some("block"));
        assert!(apply_override(&mut t, "boundary.3.velocity=1").expect_err("out of range").contains("index 3"));
        assert!(apply_override(&mut t, "material.yield_stress").is_err());
        assert!(apply_override(&mut t, "material.yield_stress.x=1").is_err());
    }
}
