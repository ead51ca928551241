//! Low-discrepancy samples for the AO kernels (thesis 5.2.1: "for faster convergence we use
//! a Halton sequence").

/// The first `n` points of the 3D Halton sequence (bases 2, 3, 5), skipping index 0
/// (the origin, a degenerate sample).
pub fn halton3(n: usize) -> Vec<[f32; 3]> {
    (1..=n as u32).map(vislab_raster::halton::halton::<3>).collect()
}

/// A per-pixel kernel rotation angle in [0, 2π) from a hash of the pixel (thesis 5.2.6),
/// so neighbouring pixels see decorrelated kernels and the noise is blurred away.
pub fn pixel_rotation(x: u32, y: u32) -> f32 {
    let mut h = x.wrapping_mul(0x8da6_b343) ^ y.wrapping_mul(0xd816_3841);
    h ^= h >> 15;
    h = h.wrapping_mul(0x2c1b_3c6d);
    h ^= h >> 12;
    (h >> 8) as f32 * (std::f32::consts::TAU / (1u32 << 24) as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halton_points_fill_the_cube_evenly() {
        let pts = halton3(4096);
        for d in 0..3 {
            let mean = pts.iter().map(|p| p[d] as f64).sum::<f64>() / pts.len() as f64;
            assert!((mean - 0.5).abs() < 2e-3, "dimension {d} mean {mean}");
            // Each of 8 bins gets 1/8 ± 1%.
            let mut bins = [0usize; 8];
            for p in &pts {
                bins[(p[d] * 8.0) as usize] += 1;
            }
            assert!(bins.iter().all(|&b| (b as f64 / 512.0 - 1.0).abs() < 0.01), "{bins:?}");
        }
    }

    #[test]
    fn rotations_are_in_range_and_vary() {
        let a: Vec<f32> = (0..64).map(|i| pixel_rotation(i % 8, i / 8)).collect();
        assert!(a.iter().all(|&r| (0.0..std::f32::consts::TAU).contains(&r)));
        let mean = a.iter().sum::<f32>() / 64.0;
        assert!((mean - std::f32::consts::PI).abs() < 0.6, "{mean}");
    }
}
