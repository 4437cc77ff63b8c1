//! The built-in scenarios, embedded from `assets/scenarios/` so the binary (and the
//! browser build) needs no files.

/// `(name, TOML text)` of every built-in scenario; the first is the default.
pub const BUILTINS: &[(&str, &str)] = &[
    ("notched_plate", include_str!("../../../assets/scenarios/notched_plate.toml")),
    ("jointed_bars", include_str!("../../../assets/scenarios/jointed_bars.toml")),
    ("tension_bar", include_str!("../../../assets/scenarios/tension_bar.toml")),
];

/// The text of a built-in scenario.
pub fn builtin_text(name: &str) -> Option<&'static str> {
    BUILTINS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}
