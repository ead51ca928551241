//! The view cell file: view cells with their PVSs, as `vislab viewcells` writes them and
//! `vislab cull --pvs FILE` loads them.
//!
//! # Format
//!
//! Plain text, one statement per line, `#` starts a comment:
//!
//! ```text
//! # vislab view cells
//! scene city                  # the scene's name ...
//! hash 3f2a9c01d4e5b677       # ... and geometry hash (vislab scene-info)
//! cells 2                     # number of view cells
//! box 0 -10 0 -10 0 5 10      # cell id, then min x y z and max x y z; a cell may have many boxes
//! box 1 0 0 -10 10 5 10
//! cut 0.87 0 0.5 4.2          # the box above is cut down to n·p ≤ d (n x y z, then d)
//! pvs 0 3 7 12                # cell id, then the object ids it may see
//! pvs 1 7 8
//! ```

use super::polytope::Plane;
use vislab_raster::Aabb;

/// View cells with PVSs, for one scene.
#[derive(Clone, Debug, PartialEq)]
pub struct PvsCells {
    pub scene: String,
    pub hash: u64,
    /// (cell, box) pairs: a cell is a union of boxes.
    pub boxes: Vec<(u32, Aabb)>,
    /// (box index, plane): the box is cut down to the points below the plane (cells
    /// that geometry-aligned planes made polytopes).
    pub cuts: Vec<(usize, Plane)>,
    /// Sorted object ids per cell.
    pub pvs: Vec<Vec<u32>>,
}

impl PvsCells {
    /// The cell whose (cut) box contains `p` (the first listed, on a shared face).
    pub fn cell_at(&self, p: glam::Vec3) -> Option<usize> {
        let inside = |k: usize, b: &Aabb| {
            (p.cmpge(b.min) & p.cmple(b.max)).all()
                && self.cuts.iter().filter(|c| c.0 == k).all(|(_, plane)| plane.distance(p) <= 0.0)
        };
        self.boxes.iter().enumerate().find(|(k, (_, b))| inside(*k, b)).map(|(_, &(c, _))| c as usize)
    }

    pub fn to_text(&self) -> String {
        let mut s =
            format!("# vislab view cells\nscene {}\nhash {:016x}\ncells {}\n", self.scene, self.hash, self.pvs.len());
        for (k, (c, b)) in self.boxes.iter().enumerate() {
            let v = [b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z].map(|x| x.to_string());
            s += &format!("box {c} {}\n", v.join(" "));
            for (_, p) in self.cuts.iter().filter(|c| c.0 == k) {
                let n = p.normal;
                s += &format!("cut {} {} {} {}\n", n.x, n.y, n.z, p.offset);
            }
        }
        for (c, p) in self.pvs.iter().enumerate() {
            let ids: Vec<String> = p.iter().map(|o| o.to_string()).collect();
            s += &format!("pvs {c} {}\n", ids.join(" ")).replace(" \n", "\n");
        }
        s
    }

    /// Parses a view cell file; errors are `LINE: problem`.
    pub fn parse(text: &str) -> Result<PvsCells, (usize, String)> {
        let (mut scene, mut hash, mut cells) = (None, None, None);
        let mut boxes: Vec<(u32, Aabb)> = vec![];
        let mut cuts: Vec<(usize, Plane)> = vec![];
        let mut pvs: Vec<Option<Vec<u32>>> = vec![];
        for (i, raw) in text.lines().enumerate() {
            let line = i + 1;
            let words: Vec<&str> = raw.split('#').next().unwrap_or("").split_whitespace().collect();
            let Some((&key, rest)) = words.split_first() else { continue };
            let count = || cells.ok_or((line, format!("'{key}' before 'cells'")));
            let id = |w: Option<&&str>, n: usize| -> Result<u32, (usize, String)> {
                let c: u32 = w.and_then(|w| w.parse().ok()).ok_or((line, format!("'{key}' needs a cell id")))?;
                if c as usize >= n {
                    return Err((line, format!("cell {c} out of range (cells {n})")));
                }
                Ok(c)
            };
            match key {
                "scene" if rest.len() == 1 => scene = Some(rest[0].to_string()),
                "hash" if rest.len() == 1 => {
                    hash = Some(
                        u64::from_str_radix(rest[0], 16)
                            .map_err(|_| (line, format!("hash '{}' is not hexadecimal", rest[0])))?,
                    )
                }
                "cells" if rest.len() == 1 => {
                    let n: usize =
                        rest[0].parse().map_err(|_| (line, format!("cells '{}' is not a count", rest[0])))?;
                    if n == 0 || n > 10_000_000 {
                        return Err((line, format!("cells {n} out of range (1 to 10000000)")));
                    }
                    cells = Some(n);
                    pvs = vec![None; n];
                }
                "box" => {
                    let n = count()?;
                    let c = id(rest.first(), n)?;
                    let v: Vec<f32> =
                        rest[1..].iter().filter_map(|w| w.parse().ok()).filter(|x: &f32| x.is_finite()).collect();
                    if v.len() != 6 || rest.len() != 7 {
                        return Err((line, "box takes a cell id and six finite numbers".into()));
                    }
                    let b = Aabb { min: glam::Vec3::new(v[0], v[1], v[2]), max: glam::Vec3::new(v[3], v[4], v[5]) };
                    if !(b.min.cmple(b.max).all()) {
                        return Err((line, "box min is above its max".into()));
                    }
                    boxes.push((c, b));
                }
                "cut" => {
                    let v: Vec<f32> =
                        rest.iter().filter_map(|w| w.parse().ok()).filter(|x: &f32| x.is_finite()).collect();
                    if v.len() != 4 || rest.len() != 4 || v[..3].iter().all(|&x| x == 0.0) {
                        return Err((line, "cut takes a non-zero normal and an offset (four finite numbers)".into()));
                    }
                    let Some(k) = boxes.len().checked_sub(1) else {
                        return Err((line, "'cut' before any 'box'".into()));
                    };
                    cuts.push((k, Plane { normal: glam::Vec3::new(v[0], v[1], v[2]), offset: v[3] }));
                }
                "pvs" => {
                    let n = count()?;
                    let c = id(rest.first(), n)?;
                    let mut ids = rest[1..]
                        .iter()
                        .map(|w| w.parse::<u32>().map_err(|_| (line, format!("object id '{w}' is not a number"))))
                        .collect::<Result<Vec<_>, _>>()?;
                    ids.sort_unstable();
                    ids.dedup();
                    if pvs[c as usize].replace(ids).is_some() {
                        return Err((line, format!("cell {c} has a second pvs line")));
                    }
                }
                _ => return Err((line, format!("cannot read '{}'", raw.trim()))),
            }
        }
        let scene = scene.ok_or((0, "no 'scene' line".to_string()))?;
        let hash = hash.ok_or((0, "no 'hash' line".to_string()))?;
        let n = cells.ok_or((0, "no 'cells' line".to_string()))?;
        let pvs = pvs
            .into_iter()
            .enumerate()
            .map(|(c, p)| p.ok_or((0, format!("cell {c} has no pvs line"))))
            .collect::<Result<Vec<_>, _>>()?;
        if (0..n as u32).any(|c| boxes.iter().all(|b| b.0 != c)) {
            return Err((0, "a cell has no box".into()));
        }
        Ok(PvsCells { scene, hash, boxes, cuts, pvs })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn sample() -> PvsCells {
        PvsCells {
            scene: "city".into(),
            hash: 0x3f2a_9c01_d4e5_b677,
            boxes: vec![
                (0, Aabb { min: Vec3::new(-10.0, 0.0, -10.0), max: Vec3::new(0.0, 5.0, 10.0) }),
                (1, Aabb { min: Vec3::new(0.0, 0.0, -10.0), max: Vec3::new(10.0, 5.0, 10.0) }),
            ],
            cuts: vec![],
            pvs: vec![vec![3, 7, 12], vec![]],
        }
    }

    #[test]
    fn cut_boxes_round_trip_and_locate_by_their_planes() {
        let mut c = sample();
        // Cell 1 becomes the part of the right box below x + z = 5; cell 0 takes the rest.
        let plane = Plane { normal: Vec3::new(1.0, 0.0, 1.0), offset: 5.0 };
        c.cuts.push((1, plane));
        c.boxes.push((0, c.boxes[1].1));
        c.cuts.push((2, plane.flipped()));
        assert_eq!(PvsCells::parse(&c.to_text()), Ok(c.clone()));
        assert_eq!(c.cell_at(Vec3::new(1.0, 1.0, 1.0)), Some(1));
        assert_eq!(c.cell_at(Vec3::new(8.0, 1.0, 1.0)), Some(0));
        let bad = c.to_text().replacen("cut 1 0 1 5", "cut 0 0 0 5", 1);
        assert!(PvsCells::parse(&bad).unwrap_err().1.contains("non-zero normal"));
    }

    #[test]
    fn text_round_trip_and_lookup() {
        let c = sample();
        assert_eq!(PvsCells::parse(&c.to_text()), Ok(c.clone()));
        assert_eq!(c.cell_at(Vec3::new(-3.0, 1.0, 0.0)), Some(0));
        assert_eq!(c.cell_at(Vec3::new(3.0, 1.0, 0.0)), Some(1));
        assert_eq!(c.cell_at(Vec3::new(30.0, 1.0, 0.0)), None);
    }

    #[test]
    fn errors_name_the_line() {
        let text = sample().to_text();
        for (bad, line, msg) in [
            (text.replace("box 1 0 0", "box 9 0 0"), 6, "cell 9 out of range"),
            (text.replace("pvs 0 3", "pvs 0 x"), 7, "object id 'x' is not a number"),
            (text.replace("box 0 -10 0 -10 0 5 10", "box 0 1 2 3"), 5, "box takes a cell id and six finite numbers"),
            (text.replace("hash 3f2a9c01d4e5b677", "hash zz"), 3, "not hexadecimal"),
            (text.replace("cells 2", "cells 0"), 4, "out of range"),
            (text.replace("pvs 1", "# no pvs"), 0, "cell 1 has no pvs line"),
            (text.replace("scene city", "teleport"), 2, "cannot read 'teleport'"),
        ] {
            let err = PvsCells::parse(&bad).unwrap_err();
            assert_eq!(err.0, line, "{err:?}");
            assert!(err.1.contains(msg), "{err:?}");
        }
    }
}
