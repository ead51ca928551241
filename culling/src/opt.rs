//! `opt` — renders exactly the ground-truth visible leaves, sorted by material, and issues
//! no query: the lower bound of any occlusion-query algorithm on a given hierarchy
//! (thesis 4.4, "OPT").

use crate::culler::{render_sorted, Culler, FrameInput, FrameReport};
use vislab_raster::device::Device;

#[derive(Default)]
pub struct Opt;

impl Culler for Opt {
    fn name(&self) -> String {
        "opt".into()
    }

    fn render_frame(&mut self, input: &FrameInput<'_>, device: &mut dyn Device) -> FrameReport {
        let h = input.hierarchy;
        let mut report = FrameReport::default();
        let mut objects = vec![];
        for l in h.leaves().filter(|&l| input.visible_leaves.get(l as usize).copied().unwrap_or(false)) {
            report.rendered_leaves.push(l);
            objects.extend_from_slice(h.objects_of(l));
        }
        render_sorted(input, &mut objects, device);
        report
    }
}
