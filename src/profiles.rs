//! Cost profiles by name (the files in `profiles/`, compiled in) or by path.

use crate::error::{Error, Result};
use std::path::Path;
use vislab_raster::device::CostProfile;

/// The profiles shipped in `profiles/`.
pub const BUILT_IN: [(&str, &str); 4] = [
    ("gf8800", include_str!("../profiles/gf8800.toml")),
    ("modern-desktop", include_str!("../profiles/modern-desktop.toml")),
    ("tiler-mobile", include_str!("../profiles/tiler-mobile.toml")),
    ("lavapipe", include_str!("../profiles/lavapipe.toml")),
];

/// A built-in profile by name, or a profile file.
pub fn load(name: &str) -> Result<CostProfile> {
    let parse = |text: &str, source: &str| {
        CostProfile::parse(text, source).map_err(|e| Error { input: e.source, line: e.line, message: e.message })
    };
    if let Some((n, text)) = BUILT_IN.iter().find(|(n, _)| *n == name) {
        return parse(text, &format!("profiles/{n}.toml"));
    }
    let path = Path::new(name);
    if path.is_file() {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        return parse(&text, name);
    }
    let known: Vec<&str> = BUILT_IN.iter().map(|p| p.0).collect();
    Err(Error::new(
        format!("--profile {name}"),
        format!("unknown profile (built in: {}; or a profile file)", known.join(", ")),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_in_profiles_parse() {
        for (name, _) in BUILT_IN {
            let p = load(name).unwrap();
            assert_eq!(p.name, name);
            assert!(p.readback_latency_us > 0.0 && p.cpu_draw_us > 0.0);
        }
    }
}
