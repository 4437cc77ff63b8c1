//! What the browser page's address asks the explorer to open: the query
//! `?scenario=NAME&set=KEY=VALUE&paused`, the page's counterpart of
//! `spgcrack explore [SCENARIO] [--set KEY=VALUE]... [--paused]`. Parsed here,
//! on every platform, so the rules are tested natively.

use super::Source;

/// The explorer's start as a page address asks it.
#[derive(Clone, Debug, PartialEq)]
pub struct Launch {
    /// The scenario (a built-in; the page has no file system).
    pub source: Source,
    /// `key.path=value` overrides, in the order given.
    pub overrides: Vec<String>,
    /// Start paused at t = 0 instead of running.
    pub paused: bool,
}

impl Launch {
    /// Parses a page's query string (`location.search`, with or without its
    /// `?`; empty: the default benchmark, running). Keys: `scenario=NAME` (a
    /// built-in, at most once), `set=KEY=VALUE` (repeatable; checked when the
    /// session is built), `paused` (no value). Values are percent-decoded;
    /// an unknown key, a bad escape or an unknown scenario is an error naming it.
    pub fn from_query(query: &str) -> Result<Launch, String> {
        let mut launch = Launch { source: Source::default_benchmark(), overrides: Vec::new(), paused: false };
        let mut scenario_given = false;
        for part in query.trim_start_matches('?').split('&').filter(|p| !p.is_empty()) {
            let (key, value) = match part.split_once('=') {
                Some((k, v)) => (decode(k)?, Some(decode(v)?)),
                None => (decode(part)?, None),
            };
            match (key.as_str(), value) {
                ("scenario", Some(name)) if !scenario_given => {
                    let Some(source) = Source::builtin(name.trim_end_matches(".toml")) else {
                        let names: Vec<&str> = solver::scenario::BUILTINS.iter().map(|(n, _)| *n).collect();
                        return Err(format!(
                            "page address: scenario={name}: no built-in scenario of that name (built-ins: {})",
                            names.join(", ")
                        ));
                    };
                    launch.source = source;
                    scenario_given = true;
                }
                ("scenario", Some(_)) => return Err("page address: scenario= is given twice".into()),
                ("scenario", None) => {
                    return Err("page address: scenario takes a name, e.g. scenario=jointed_bars".into());
                }
                ("set", Some(set)) if set.contains('=') => launch.overrides.push(set),
                ("set", _) => return Err(format!("page address: {part}: set= takes KEY=VALUE, e.g. set=mesh.k=2")),
                ("paused", None) => launch.paused = true,
                ("paused", Some(_)) => return Err(format!("page address: {part}: paused takes no value")),
                _ => {
                    return Err(format!(
                        "page address: {part}: unknown parameter (allowed: scenario=NAME, set=KEY=VALUE, paused)"
                    ));
                }
            }
        }
        Ok(launch)
    }
}

/// `s` percent-decoded (`%XX` as a byte, `+` as a space, so a plus sign is
/// written `%2B`), as UTF-8.
fn decode(s: &str) -> Result<String, String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'+' => out.push(b' '),
            b'%' => {
                let hex = s
                    .get(i + 1..i + 3)
                    .filter(|h| h.bytes().all(|b| b.is_ascii_hexdigit()))
                    .and_then(|h| u8::from_str_radix(h, 16).ok());
                let Some(b) = hex else {
                    return Err(format!("page address: {s}: a % is followed by two hex digits (%3D is =)"));
                };
                out.push(b);
                i += 2;
            }
            b => out.push(b),
        }
        i += 1;
    }
    String::from_utf8(out).map_err(|_| format!("page address: {s}: not UTF-8 once decoded"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_empty_query_runs_the_default_benchmark() {
        for q in ["", "?"] {
            let l = Launch::from_query(q).expect("valid");
            assert_eq!(l, Launch { source: Source::default_benchmark(), overrides: vec![], paused: false });
        }
    }

    #[test]
    fn scenario_overrides_and_pause_are_read_in_order_and_decoded() {
        let l = Launch::from_query("?scenario=jointed_bars&set=mesh.k%3D2&paused&set=time.end_time=1e-3").expect("ok");
        assert_eq!(l.source, Source::builtin("jointed_bars").expect("built in"));
        assert_eq!(l.overrides, ["mesh.k=2", "time.end_time=1e-3"]);
        assert!(l.paused);
        let named =
            Launch::from_query("scenario=tension_bar.toml&set=crack.enabled+%3D+false&set=time.end_time=1e%2B0")
                .expect("ok");
        assert_eq!(named.source.origin, "built-in tension_bar");
        assert_eq!(named.overrides, ["crack.enabled = false", "time.end_time=1e+0"]);
        assert!(!named.paused);
    }

    #[test]
    fn bad_queries_are_refused_with_the_part_named() {
        let cases = [
            ("?scenario=nope", "scenario=nope: no built-in scenario of that name (built-ins: notched_plate"),
            ("?scenario=jointed_bars&scenario=notched_plate", "scenario= is given twice"),
            ("?set=mesh.k", "set=mesh.k: set= takes KEY=VALUE"),
            ("?set", "set: set= takes KEY=VALUE"),
            ("?paused=yes", "paused=yes: paused takes no value"),
            ("?speed=2", "speed=2: unknown parameter (allowed: scenario=NAME, set=KEY=VALUE, paused)"),
            ("?set=mesh.k%3", "mesh.k%3: a % is followed by two hex digits"),
            ("?set=a%FF=1", "a%FF=1: not UTF-8"),
            ("?set=a%+F=1", "a%+F=1: a % is followed by two hex digits"),
            ("?set=a%é=1", "a%é=1: a % is followed by two hex digits"),
            ("?scenario", "scenario takes a name"),
        ];
        for (q, said) in cases {
            let e = Launch::from_query(q).expect_err(q);
            assert!(e.starts_with("page address: ") && e.contains(said), "{q}: {e}");
        }
    }
}
