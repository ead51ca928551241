//! Cost profiles: the few named parameters of the simulated device's linear cost model,
//! read from small text files (`key = value`, `#` comments, TOML-compatible) in
//! `profiles/`. Every parameter is documented with its source in those files.

use std::fmt;

/// The cost model's parameters. CPU costs are charged to the CPU clock, GPU costs to
/// the GPU clock; times in microseconds, per-item costs in nanoseconds.
#[derive(Clone, Debug, PartialEq)]
pub struct CostProfile {
    pub name: String,
    /// CPU: issuing one draw call.
    pub cpu_draw_us: f64,
    /// CPU: issuing one occlusion query (whatever its number of boxes).
    pub cpu_query_us: f64,
    /// CPU: one render-state change (shader / colour and depth writes).
    pub cpu_state_change_us: f64,
    /// CPU: one non-blocking poll of a query result (also charged by a wait).
    pub cpu_poll_us: f64,
    /// CPU: visiting one hierarchy node during traversal.
    pub cpu_node_ns: f64,
    /// CPU: sorting one render-queue item by material.
    pub cpu_sort_item_ns: f64,
    /// GPU: fixed cost of a draw call.
    pub gpu_draw_us: f64,
    /// GPU: per submitted triangle (transform and setup).
    pub gpu_triangle_ns: f64,
    /// GPU: per rasterized (depth-tested) fragment.
    pub gpu_fragment_ns: f64,
    /// GPU: per shaded fragment (one that passes the depth test), times the material's
    /// shader cost.
    pub gpu_shaded_fragment_ns: f64,
    /// GPU: fixed cost of an occlusion query.
    pub gpu_query_us: f64,
    /// GPU: per rasterized fragment of a query's boxes.
    pub gpu_query_fragment_ns: f64,
    /// GPU: one render-state change (pipeline flush).
    pub gpu_state_change_us: f64,
    /// Time from a query's completion on the GPU until the CPU can read its result.
    pub readback_latency_us: f64,
    /// CPU: fixed cost of a frame, paid when it ends (final submission and
    /// synchronisation).
    pub frame_us: f64,
}

/// A malformed profile: the file, the line, the field and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ProfileError {
    pub source: String,
    pub line: Option<usize>,
    pub message: String,
}

impl fmt::Display for ProfileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{}: {}", self.source, l, self.message),
            None => write!(f, "{}: {}", self.source, self.message),
        }
    }
}

impl std::error::Error for ProfileError {}

/// The numeric fields, in file order.
const FIELDS: [&str; 15] = [
    "cpu_draw_us",
    "cpu_query_us",
    "cpu_state_change_us",
    "cpu_poll_us",
    "cpu_node_ns",
    "cpu_sort_item_ns",
    "gpu_draw_us",
    "gpu_triangle_ns",
    "gpu_fragment_ns",
    "gpu_shaded_fragment_ns",
    "gpu_query_us",
    "gpu_query_fragment_ns",
    "gpu_state_change_us",
    "readback_latency_us",
    "frame_us",
];

impl CostProfile {
    fn field(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "cpu_draw_us" => &mut self.cpu_draw_us,
            "cpu_query_us" => &mut self.cpu_query_us,
            "cpu_state_change_us" => &mut self.cpu_state_change_us,
            "cpu_poll_us" => &mut self.cpu_poll_us,
            "cpu_node_ns" => &mut self.cpu_node_ns,
            "cpu_sort_item_ns" => &mut self.cpu_sort_item_ns,
            "gpu_draw_us" => &mut self.gpu_draw_us,
            "gpu_triangle_ns" => &mut self.gpu_triangle_ns,
            "gpu_fragment_ns" => &mut self.gpu_fragment_ns,
            "gpu_shaded_fragment_ns" => &mut self.gpu_shaded_fragment_ns,
            "gpu_query_us" => &mut self.gpu_query_us,
            "gpu_query_fragment_ns" => &mut self.gpu_query_fragment_ns,
            "gpu_state_change_us" => &mut self.gpu_state_change_us,
            "readback_latency_us" => &mut self.readback_latency_us,
            "frame_us" => &mut self.frame_us,
            _ => return None,
        })
    }

    /// A profile with every cost zero (tests build on it).
    pub fn zero(name: &str) -> Self {
        CostProfile {
            name: name.into(),
            cpu_draw_us: 0.0,
            cpu_query_us: 0.0,
            cpu_state_change_us: 0.0,
            cpu_poll_us: 0.0,
            cpu_node_ns: 0.0,
            cpu_sort_item_ns: 0.0,
            gpu_draw_us: 0.0,
            gpu_triangle_ns: 0.0,
            gpu_fragment_ns: 0.0,
            gpu_shaded_fragment_ns: 0.0,
            gpu_query_us: 0.0,
            gpu_query_fragment_ns: 0.0,
            gpu_state_change_us: 0.0,
            readback_latency_us: 0.0,
            frame_us: 0.0,
        }
    }

    /// Parses a profile file; every field must be given once, as a finite number ≥ 0.
    pub fn parse(text: &str, source: &str) -> Result<CostProfile, ProfileError> {
        let err = |line: Option<usize>, message: String| ProfileError { source: source.into(), line, message };
        let mut p = CostProfile::zero(source);
        let mut seen = [false; FIELDS.len()];
        for (i, raw) in text.lines().enumerate() {
            let line = raw.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let Some((key, value)) = line.split_once('=') else {
                return Err(err(Some(i + 1), format!("expected 'key = value', got '{line}'")));
            };
            let (key, value) = (key.trim(), value.trim());
            if key == "name" {
                p.name = value.trim_matches('"').to_string();
                continue;
            }
            let Some(k) = FIELDS.iter().position(|f| *f == key) else {
                return Err(err(Some(i + 1), format!("unknown field '{key}' (known: name, {})", FIELDS.join(", "))));
            };
            let v: f64 =
                value.parse().map_err(|_| err(Some(i + 1), format!("field '{key}': '{value}' is not a number")))?;
            if !v.is_finite() || v < 0.0 {
                return Err(err(Some(i + 1), format!("field '{key}': must be a finite number ≥ 0, got {value}")));
            }
            if std::mem::replace(&mut seen[k], true) {
                return Err(err(Some(i + 1), format!("field '{key}' given twice")));
            }
            if let Some(f) = p.field(key) {
                *f = v;
            }
        }
        if let Some(k) = seen.iter().position(|s| !s) {
            return Err(err(None, format!("field '{}' is missing", FIELDS[k])));
        }
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn full() -> String {
        FIELDS.iter().enumerate().map(|(i, f)| format!("{f} = {}.5\n", i)).collect()
    }

    #[test]
    fn parses_all_fields_and_names_bad_ones() {
        let p = CostProfile::parse(&format!("name = \"x\"\n# comment\n{}", full()), "x.toml").unwrap();
        assert_eq!(p.name, "x");
        assert_eq!(p.cpu_draw_us, 0.5);
        assert_eq!(p.readback_latency_us, 13.5);
        let e = CostProfile::parse(&full().replace("gpu_draw_us = 6.5", "gpu_draw_us = fast"), "x.toml").unwrap_err();
        assert!(e.message.contains("'gpu_draw_us'") && e.line == Some(7), "{e}");
        let e = CostProfile::parse(&full().replace("cpu_poll_us = 3.5\n", ""), "x.toml").unwrap_err();
        assert!(e.message.contains("'cpu_poll_us' is missing"), "{e}");
        let e = CostProfile::parse(&format!("{}bogus = 1\n", full()), "x.toml").unwrap_err();
        assert!(e.message.contains("unknown field 'bogus'"), "{e}");
        let e = CostProfile::parse(&full().replace("cpu_node_ns = 4.5", "cpu_node_ns = -1"), "x.toml").unwrap_err();
        assert!(e.message.contains("≥ 0"), "{e}");
        let e = CostProfile::parse("just words\n", "x.toml").unwrap_err();
        assert_eq!(e.line, Some(1));
    }
}
