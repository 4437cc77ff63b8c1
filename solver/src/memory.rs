//! What a run's memory will be, estimated before it is allocated, against a
//! limit (`--max-memory`, default the memory this machine has available).
//!
//! The figures were measured with the maximum resident set of release runs:
//! the tension bar's block at 16 000 and 128 000 hexahedra took 28 and 152 MB
//! (1.11 KB per element, nodes, state and tables included; 2.54 KB before the
//! elements of one shape shared their reference data, 2026-12-22), and the notched
//! plate grew by 12.7 MB when 74 elements became patches of 64 particles
//! (2.7 KB per particle, shape-function tables, state and crack data included).

/// Bytes a run needs before its mesh: program, thread pool, buffers (B).
pub const BASE_BYTES: u64 = 16 << 20;
/// Bytes per hexahedron, with its share of nodes, state and tables (B).
pub const BYTES_PER_ELEMENT: u64 = 1_100;
/// Bytes per SPG particle, with its shape-function table and state (B).
pub const BYTES_PER_PARTICLE: u64 = 2_700;

/// The estimated peak memory of a run with `elements` hexahedra of which
/// `particles` SPG particles have been made (B).
pub fn estimate(elements: u64, particles: u64) -> u64 {
    BASE_BYTES
        .saturating_add(elements.saturating_mul(BYTES_PER_ELEMENT))
        .saturating_add(particles.saturating_mul(BYTES_PER_PARTICLE))
}

/// The memory this machine has available now (`MemAvailable` of
/// `/proc/meminfo`, B), or `None` where that cannot be read.
pub fn available() -> Option<u64> {
    #[cfg(target_os = "linux")]
    {
        let text = std::fs::read_to_string("/proc/meminfo").ok()?;
        let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
        let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
        kib.checked_mul(1024)
    }
    #[cfg(not(target_os = "linux"))]
    {
        None
    }
}

/// The default limit: the memory available now, or no limit where that is
/// unknown (B).
pub fn default_limit() -> u64 {
    available().unwrap_or(u64::MAX)
}

/// A byte count as a message shows it: "1.50 GiB", "320 MiB".
pub fn format_bytes(bytes: u64) -> String {
    const GIB: f64 = (1u64 << 30) as f64;
    const MIB: f64 = (1u64 << 20) as f64;
    let b = bytes as f64;
    if bytes == u64::MAX {
        "unlimited".to_string()
    } else if b >= GIB {
        format!("{:.2} GiB", b / GIB)
    } else {
        format!("{:.0} MiB", (b / MIB).ceil())
    }
}

/// Parses a memory size: a byte count (`2e9`, `2000000000`) or a number with a
/// unit: `K`/`KiB`, `M`/`MiB`, `G`/`GiB`, `T`/`TiB` (powers of 1024), `KB`, `MB`,
/// `GB`, `TB` (powers of 1000). At least 1 MiB.
pub fn parse_size(text: &str) -> Result<u64, String> {
    let t = text.trim();
    // The unit is the trailing run of letters ("2e9" has none).
    let (num, unit) = match t.parse::<f64>() {
        Ok(_) => (t, ""),
        Err(_) => t.split_at(t.trim_end_matches(|c: char| c.is_ascii_alphabetic()).len()),
    };
    let factor: f64 = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1.0,
        "k" | "kib" => 1024.0,
        "m" | "mib" => 1024.0 * 1024.0,
        "g" | "gib" => 1024.0 * 1024.0 * 1024.0,
        "t" | "tib" => 1024.0 * 1024.0 * 1024.0 * 1024.0,
        "kb" => 1e3,
        "mb" => 1e6,
        "gb" => 1e9,
        "tb" => 1e12,
        other => return Err(format!("unknown unit {other:?} (use B, KiB, MiB, GiB, TiB, KB, MB, GB or TB)")),
    };
    let value: f64 = num.trim().parse().map_err(|_| format!("{text:?} is not a size such as 8GiB or 500MB"))?;
    let bytes = value * factor;
    if !(bytes >= (1u64 << 20) as f64) || !bytes.is_finite() {
        return Err(format!("{text:?}: must be a finite size of at least 1 MiB"));
    }
    Ok(if bytes >= u64::MAX as f64 { u64::MAX } else { bytes as u64 })
}

/// Refuses `needed` bytes above `limit`, saying what needs them (`what`, only
/// formatted on refusal) and how to go on.
pub fn check(what: impl FnOnce() -> String, needed: u64, limit: u64) -> Result<(), String> {
    if needed <= limit {
        return Ok(());
    }
    Err(format!(
        "{} needs about {}, more than --max-memory {} ({}); raise --max-memory, or coarsen the mesh",
        what(),
        format_bytes(needed),
        format_bytes(limit),
        if available().is_some_and(|a| a == limit) { "the memory available now" } else { "the limit given" }
    ))
}

/// [`check`] for a mesh of `elements` hexahedra before its model is built.
pub fn check_mesh(what: &str, elements: u64, limit: u64) -> Result<(), String> {
    check(|| format!("{what} of {elements} elements"), estimate(elements, 0), limit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_their_units() {
        assert_eq!(parse_size("8GiB"), Ok(8 << 30));
        assert_eq!(parse_size("500 MB"), Ok(500_000_000));
        assert_eq!(parse_size("2e9"), Ok(2_000_000_000));
        assert_eq!(parse_size("1.5g"), Ok(3 << 29));
        assert!(parse_size("10").is_err(), "below 1 MiB");
        assert!(parse_size("nan GiB").is_err());
        assert!(parse_size("-1GiB").is_err());
        assert!(parse_size("3 parsecs").expect_err("refused").contains("unknown unit"));
        assert_eq!(parse_size("1e30"), Ok(u64::MAX));
    }

    #[test]
    fn estimate_follows_the_measured_rates() {
        // The 128 000-element block measured 152 MB of resident memory.
        let e = estimate(128_000, 0) as f64;
        assert!((e / 152e6 - 1.0).abs() < 0.1, "{e}");
        assert_eq!(estimate(u64::MAX, 1), u64::MAX, "saturates, never wraps");
        assert!(
            check(|| "the mesh".into(), 2 << 30, 1 << 30)
                .expect_err("refused")
                .contains("2.00 GiB, more than --max-memory 1.00 GiB")
        );
        assert!(check(|| "the mesh".into(), 1 << 30, 1 << 30).is_ok());
    }
}
