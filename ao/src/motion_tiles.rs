//! Which screen regions hold moving pixels, as a summed-area table over 8×8 tiles, so
//! TSSAO's neighbourhood test (eq. 5.9) runs only where a kernel can reach motion.

use crate::gbuffer::GBuffer;

const TILE: u32 = 8;

/// Moving-pixel counts of 8×8 tiles, summed over rectangles in O(1).
#[derive(Clone, Debug)]
pub struct MotionTiles {
    tiles_x: u32,
    tiles_y: u32,
    /// (tiles_x + 1) × (tiles_y + 1) prefix sums.
    sat: Vec<u32>,
}

impl MotionTiles {
    pub fn new(g: &GBuffer) -> MotionTiles {
        let (tx, ty) = (g.width.div_ceil(TILE), g.height.div_ceil(TILE));
        let mut count = vec![0u32; (tx * ty) as usize];
        for (i, _) in g.moving.iter().enumerate().filter(|(_, &m)| m) {
            let (x, y) = (i as u32 % g.width, i as u32 / g.width);
            count[((y / TILE) * tx + x / TILE) as usize] += 1;
        }
        let stride = (tx + 1) as usize;
        let mut sat = vec![0u32; stride * (ty + 1) as usize];
        for y in 0..ty as usize {
            let mut row = 0;
            for x in 0..tx as usize {
                row += count[y * tx as usize + x];
                sat[(y + 1) * stride + x + 1] = sat[y * stride + x + 1] + row;
            }
        }
        MotionTiles { tiles_x: tx, tiles_y: ty, sat }
    }

    /// Whether the frame has any moving pixel.
    pub fn any(&self) -> bool {
        self.sat.last() != Some(&0)
    }

    /// Whether any moving pixel lies within `reach` pixels (a square) of pixel (x, y).
    pub fn any_near(&self, x: u32, y: u32, reach: f32) -> bool {
        if !self.any() {
            return false;
        }
        let span = |c: u32, tiles: u32| {
            let r = reach.min((tiles * TILE) as f32);
            let lo = ((c as f32 - r).max(0.0) as u32 / TILE).min(tiles - 1);
            let hi = ((c as f32 + r).max(0.0) as u32 / TILE).min(tiles - 1);
            (lo as usize, hi as usize + 1)
        };
        let (x0, x1) = span(x, self.tiles_x);
        let (y0, y1) = span(y, self.tiles_y);
        let s = (self.tiles_x + 1) as usize;
        self.sat[y1 * s + x1] + self.sat[y0 * s + x0] > self.sat[y0 * s + x1] + self.sat[y1 * s + x0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Mat4;

    #[test]
    fn finds_exactly_the_tiles_within_reach() {
        let (w, h) = (50u32, 30u32);
        let n = (w * h) as usize;
        let mut moving = vec![false; n];
        moving[(17 * w + 33) as usize] = true; // tile (4, 2)
        let mut g = GBuffer::background(w, h, Mat4::IDENTITY, Mat4::IDENTITY);
        g.moving = moving;
        let t = MotionTiles::new(&g);
        assert!(t.any_near(33, 17, 0.0));
        assert!(t.any_near(10, 10, f32::INFINITY));
        assert!(!t.any_near(10, 10, 5.0)); // tiles 0..1 only
        assert!(t.any_near(25, 17, 8.0)); // reaches x = 33 → tile 4
        assert!(!t.any_near(33, 2, 3.0)); // tile row 0 only
    }
}
