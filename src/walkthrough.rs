//! Walkthroughs: named deterministic camera paths with a fixed frame count, keyframed
//! as Catmull-Rom splines through eye positions and look-at targets.
//!
//! # Path file format
//!
//! Plain text, one statement per line, `#` starts a comment:
//!
//! ```text
//! # vislab camera path
//! name street
//! frames 600          # frame count (≥ 1)
//! fov 60              # vertical field of view in degrees (0 < fov < 180)
//! near 0.1            # near and far plane distances (0 < near < far)
//! far 2000
//! key 0 1.7 0  0 1.7 -10   # eye x y z, then target x y z; at least two keys
//! key 0 1.7 -50  0 1.7 -60
//! ```
//!
//! Keys are spread evenly over the frames; the eye and the target each follow a
//! uniform Catmull-Rom spline through their keys.

use crate::error::{Error, Result};
use glam::Vec3;
use vislab_raster::{Aabb, Camera};

/// One keyframe: where the eye is and what it looks at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Key {
    pub eye: Vec3,
    pub target: Vec3,
}

/// A camera path; see the module documentation.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraPath {
    pub name: String,
    pub frames: u32,
    pub fov_deg: f32,
    pub near: f32,
    pub far: f32,
    pub keys: Vec<Key>,
}

impl CameraPath {
    /// The camera at `frame` (clamped to the path).
    pub fn camera(&self, frame: u32) -> Camera {
        let n = self.keys.len();
        let u = if self.frames > 1 {
            frame.min(self.frames - 1) as f32 / (self.frames - 1) as f32 * (n - 1) as f32
        } else {
            0.0
        };
        let i = (u.floor() as usize).min(n.saturating_sub(2));
        let t = u - i as f32;
        let k = |j: isize| self.keys[(i as isize + j).clamp(0, n as isize - 1) as usize];
        let eye = catmull_rom(k(-1).eye, k(0).eye, k(1).eye, k(2).eye, t);
        let target = catmull_rom(k(-1).target, k(0).target, k(1).target, k(2).target, t);
        Camera::look_at(eye, target, self.fov_deg.to_radians(), self.near, self.far)
    }

    /// The path in the file format of the module documentation.
    pub fn to_text(&self) -> String {
        let mut s = format!(
            "# vislab camera path\nname {}\nframes {}\nfov {}\nnear {}\nfar {}\n",
            self.name, self.frames, self.fov_deg, self.near, self.far
        );
        for k in &self.keys {
            let (e, t) = (k.eye, k.target);
            s += &format!("key {} {} {} {} {} {}\n", e.x, e.y, e.z, t.x, t.y, t.z);
        }
        s
    }

    /// Parses the file format; `source` names the input in errors.
    pub fn parse(text: &str, source: &str) -> Result<CameraPath> {
        let mut path =
            CameraPath { name: "custom".into(), frames: 0, fov_deg: 60.0, near: 0.1, far: 1000.0, keys: vec![] };
        for (i, raw) in text.lines().enumerate() {
            let line = raw.split('#').next().unwrap_or("").trim();
            let err = |m: String| Error::at_line(source, i + 1, m);
            let mut words = line.split_whitespace();
            let Some(word) = words.next() else { continue };
            let nums: Vec<&str> = words.collect();
            let number = |what: &str| -> Result<f32> {
                match nums.as_slice() {
                    [v] => v
                        .parse::<f32>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| err(format!("{what} must be a finite number, got '{v}'"))),
                    _ => Err(err(format!("{what} takes one number"))),
                }
            };
            match word {
                "name" => path.name = nums.join(" "),
                "frames" => {
                    let f = number("frames")?;
                    if f < 1.0 || f.fract() != 0.0 || f > 1e7 {
                        return Err(err(format!("frames must be a whole number from 1 to 10000000, got {f}")));
                    }
                    path.frames = f as u32;
                }
                "fov" => path.fov_deg = number("fov")?,
                "near" => path.near = number("near")?,
                "far" => path.far = number("far")?,
                "key" => {
                    let v: Vec<f32> =
                        nums.iter().filter_map(|s| s.parse::<f32>().ok()).filter(|v| v.is_finite()).collect();
                    if nums.len() != 6 || v.len() != 6 {
                        return Err(err("key takes six finite numbers: eye x y z, target x y z".into()));
                    }
                    path.keys.push(Key { eye: Vec3::new(v[0], v[1], v[2]), target: Vec3::new(v[3], v[4], v[5]) });
                }
                other => {
                    return Err(err(format!(
                        "unknown statement '{other}' (expected name, frames, fov, near, far or key)"
                    )))
                }
            }
        }
        path.validate(source)?;
        Ok(path)
    }

    /// Checks what [`CameraPath::camera`] needs.
    pub fn validate(&self, source: &str) -> Result<()> {
        let bad = |m: &str| Err(Error::new(source, m));
        if self.frames == 0 {
            return bad("path has no 'frames' statement (frame count ≥ 1)");
        }
        if self.keys.len() < 2 {
            return bad("path needs at least two 'key' lines");
        }
        if !(self.fov_deg > 0.0 && self.fov_deg < 180.0) {
            return bad("fov must lie strictly between 0 and 180 degrees");
        }
        if !(self.near > 0.0 && self.far > self.near) {
            return bad("near and far must satisfy 0 < near < far");
        }
        if self.keys.iter().any(|k| (k.target - k.eye).length_squared() < 1e-12) {
            return bad("a key's target equals its eye position");
        }
        Ok(())
    }

    /// `auto/orbit`: once around the bounds, looking at their centre from above.
    pub fn orbit(bounds: &Aabb, frames: u32) -> CameraPath {
        let (c, e) = (bounds.center(), bounds.extent());
        let r = 0.5 * e.length().max(1e-3) * 1.3;
        let keys = (0..=12)
            .map(|k| {
                let a = std::f32::consts::TAU * k as f32 / 12.0;
                Key { eye: c + Vec3::new(r * libm::cosf(a), 0.35 * r, r * libm::sinf(a)), target: c }
            })
            .collect();
        CameraPath { name: "auto/orbit".into(), frames, fov_deg: 60.0, near: r * 1e-3, far: r * 4.0, keys }
    }

    /// `auto/fly`: through the bounds along their long diagonal at a low, middle and high
    /// height, looking where it goes.
    pub fn fly(bounds: &Aabb, frames: u32) -> CameraPath {
        let (lo, e) = (bounds.min, bounds.extent().max(Vec3::splat(1e-3)));
        let at = |fx: f32, fy: f32, fz: f32| lo + e * Vec3::new(fx, fy, fz);
        let eyes = [
            at(0.1, 0.1, 0.1),
            at(0.9, 0.1, 0.9),
            at(0.9, 0.5, 0.1),
            at(0.1, 0.5, 0.9),
            at(0.1, 0.9, 0.1),
            at(0.9, 0.9, 0.9),
        ];
        let keys = eyes
            .iter()
            .enumerate()
            .map(|(i, &eye)| {
                let next = if i + 1 < eyes.len() { eyes[i + 1] } else { eye + (eye - eyes[i - 1]) };
                Key { eye, target: next }
            })
            .collect();
        let d = e.length();
        CameraPath { name: "auto/fly".into(), frames, fov_deg: 60.0, near: d * 1e-4, far: d * 2.0, keys }
    }
}

fn catmull_rom(p0: Vec3, p1: Vec3, p2: Vec3, p3: Vec3, t: f32) -> Vec3 {
    let (t2, t3) = (t * t, t * t * t);
    0.5 * (2.0 * p1 + (p2 - p0) * t + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t2 + (3.0 * p1 - p0 - 3.0 * p2 + p3) * t3)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> CameraPath {
        CameraPath {
            name: "t".into(),
            frames: 11,
            fov_deg: 50.0,
            near: 0.5,
            far: 900.0,
            keys: vec![
                Key { eye: Vec3::ZERO, target: Vec3::NEG_Z },
                Key { eye: Vec3::new(10.0, 0.0, 0.0), target: Vec3::new(10.0, 0.0, -1.0) },
                Key { eye: Vec3::new(10.0, 5.0, 0.0), target: Vec3::new(10.0, 5.0, -1.0) },
            ],
        }
    }

    #[test]
    fn passes_through_keys() {
        let p = sample();
        assert!(p.camera(0).position.abs_diff_eq(Vec3::ZERO, 1e-5));
        assert!(p.camera(5).position.abs_diff_eq(Vec3::new(10.0, 0.0, 0.0), 1e-4));
        assert!(p.camera(10).position.abs_diff_eq(Vec3::new(10.0, 5.0, 0.0), 1e-4));
        assert!(p.camera(99).position.abs_diff_eq(Vec3::new(10.0, 5.0, 0.0), 1e-4));
    }

    #[test]
    fn text_round_trip() {
        let p = sample();
        assert_eq!(CameraPath::parse(&p.to_text(), "x").unwrap(), p);
    }

    #[test]
    fn parse_errors_name_the_line() {
        let cases = [
            ("frames 10\nkey 0 0 0 1 1 1\nkey 0 0 1\n", 3, "six finite numbers"),
            ("frames ten\n", 1, "finite number"),
            ("frames 0\n", 1, "whole number"),
            ("frames 5\nwobble 3\n", 2, "unknown statement"),
            ("frames 5\nkey 0 0 0 NaN 1 1\n", 2, "six finite"),
        ];
        for (text, line, msg) in cases {
            let e = CameraPath::parse(text, "p.path").unwrap_err();
            assert_eq!(e.line, Some(line), "{text}");
            assert!(e.message.contains(msg), "{e}");
        }
        let e = CameraPath::parse("frames 5\nkey 0 0 0 1 1 1\n", "p.path").unwrap_err();
        assert!(e.message.contains("two 'key'"), "{e}");
        let e = CameraPath::parse("frames 5\nnear 0\nkey 0 0 0 1 1 1\nkey 1 0 0 1 1 1\n", "p.path").unwrap_err();
        assert!(e.message.contains("near"), "{e}");
    }

    #[test]
    fn auto_paths_are_valid_and_stay_near_bounds() {
        let b = Aabb::new(Vec3::new(-5.0, 0.0, -5.0), Vec3::new(5.0, 3.0, 5.0));
        for p in [CameraPath::orbit(&b, 100), CameraPath::fly(&b, 100)] {
            p.validate("auto").unwrap();
            for f in 0..100 {
                let c = p.camera(f);
                assert!(c.position.is_finite() && c.forward.is_finite());
                assert!((c.position - b.center()).length() < 3.0 * b.extent().length());
            }
        }
    }
}
