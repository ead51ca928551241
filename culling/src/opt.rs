//! `opt` — renders exactly the ground-truth visible leaves, front to back, and issues no
//! query: the lower bound of any occlusion-query algorithm on a given hierarchy (thesis
//! 4.4, "OPT").

use crate::culler::{box_distance, render_leaf, Culler, FrameInput, FrameReport};
use vislab_raster::device::Device;

#[derive(Default)]
pub struct Opt;

impl Culler for Opt {
    fn name(&self) -> String {
        "opt".into()
    }

    fn render_frame(&mut self, input: &FrameInput<'_>, device: &mut dyn Device) -> FrameReport {
        let h = input.hierarchy;
        let eye = input.camera.position;
        let mut leaves: Vec<_> =
            h.leaves().filter(|&l| input.visible_leaves.get(l as usize).copied().unwrap_or(false)).collect();
        leaves.sort_by(|&a, &b| {
            box_distance(&h.node(a).bounds, eye).total_cmp(&box_distance(&h.node(b).bounds, eye)).then(a.cmp(&b))
        });
        let mut report = FrameReport::default();
        for l in leaves {
            render_leaf(h, l, device, &mut report);
        }
        report
    }
}
