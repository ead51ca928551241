//! `vislab explain tssao`: TSSAO's teaching maps of one walkthrough frame — pixels by
//! frames since their last invalidation (fig. 5.7) and convergence — with the AO beside.

use crate::ao_experiment::render_frame;
use crate::ao_output::age_colours;
use crate::error::{Error, Result};
use crate::experiment::OutDir;
use crate::scenes::LoadedScene;
use crate::walkthrough::CameraPath;
use vislab_ao::guard::GuardBand;
use vislab_ao::{Tssao, TssaoFrame, TssaoParams};
use vislab_raster::{images, Channels, Rasterizer};

/// Runs TSSAO from frame 0 to `frame` and writes the maps of `frame`.
pub fn write(out: &OutDir, s: &LoadedScene, path: &CameraPath, frame: u32, width: u32, height: u32) -> Result<()> {
    let band = GuardBand::new(width, height, 0.0);
    let mut r = Rasterizer::new(width, height, Channels { ids: true, gbuffer: true });
    let params = TssaoParams::default();
    let mut t = Tssao::new(params);
    let mut last: Option<TssaoFrame> = None;
    for f in 0..=frame {
        let fb = render_frame(&mut r, s, &path.camera(f), f, &band)?;
        last = Some(t.step(fb.outer));
    }
    let t = last.ok_or_else(|| Error::new("--frame", "no frame rendered"))?;
    let grey: Vec<[u8; 3]> = t.convergence.iter().map(|&c| [(c * 255.0) as u8; 3]).collect();
    let ao: Vec<[u8; 3]> = t.ao.iter().map(|&v| [(v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8; 3]).collect();
    for (name, px) in [("tssao_age", age_colours(&t, params.c_spatial)), ("tssao_convergence", grey), ("tssao_ao", ao)]
    {
        let p = out.path(&format!("{name}.png"))?;
        images::write_png(&p, width, height, &px).map_err(|e| Error::new(p.display().to_string(), e))?;
    }
    let captions = "tssao_age.png: red pixels were invalidated just now, fading to black over 30 frames; white ones sample at the converged rate;\n\
dark blue ones entered the screen this frame (thesis fig. 5.7).\n\
Look for disocclusions trailing moving objects and the screen edges entering the view.\n\
tssao_convergence.png: conv(p) = min(n_t, n_max)/n_max, black 0, white 1; tssao_ao.png: TSSAO's AO.\n\
Where it is dark TSSAO spends k1 = 32 samples and the spatial filter; where it is bright only k2 = 8.\n";
    out.write("captions.txt", captions)?;
    crate::say!("{captions}wrote tssao to {}", out.root().display());
    Ok(())
}
