//! Export GIF: the frames the timeline keeps of the branch shown, up to the
//! time shown, drawn offscreen with the view's camera and options and written
//! as an animated GIF ([`crate::render::gif`]) on a thread of its own. Native
//! only: the browser has no blocking offscreen device.

use crate::render::gif::GifFrames;
use crate::render::offscreen::Offscreen;
use crate::render::{Camera, ColourRange, Scene, ViewOptions};
use solver::Frame;
use std::path::Path;
use std::sync::Arc;

/// Pictures at most in one GIF (12 s at 10 per second); more frames are thinned evenly.
pub const MAX_PICTURES: usize = 120;

/// The frames a GIF of `count` frames shows: all, or [`MAX_PICTURES`] evenly
/// spread, the first and the last among them.
pub fn picture_indices(count: usize) -> Vec<usize> {
    if count <= MAX_PICTURES {
        return (0..count).collect();
    }
    (0..MAX_PICTURES).map(|i| i * (count - 1) / (MAX_PICTURES - 1)).collect()
}

/// Draws `frames` (in time order) with `camera` and `options` at `size`
/// pixels and writes the GIF to `path` (through a temporary name). An
/// automatic colour range is fixed to the last frame's, so a colour means the
/// same value throughout. `progress(done, total)` follows the pictures.
/// Returns the pictures written.
pub fn export_gif(
    frames: &[Arc<Frame>],
    camera: &Camera,
    options: &ViewOptions,
    size: [u32; 2],
    path: &Path,
    mut progress: impl FnMut(usize, usize),
) -> Result<usize, String> {
    let last = frames.last().ok_or("no frames to export yet")?;
    let [w, h] = size;
    if !(1..=u16::MAX as u32).contains(&w) || !(1..=u16::MAX as u32).contains(&h) {
        return Err(format!("{w}x{h}: a GIF is 1 to 65535 pixels on a side"));
    }
    let mut options = *options;
    if options.range == ColourRange::Auto {
        let (lo, hi) = options.colour_range(last);
        options.range = ColourRange::Fixed(lo, hi);
    }
    let mut gpu = Offscreen::new()?;
    let mut gif = GifFrames::new(w as u16, h as u16);
    let indices = picture_indices(frames.len());
    let mut scene = Scene::default();
    for (done, &i) in indices.iter().enumerate() {
        progress(done, indices.len());
        scene.rebuild(&frames[i], &options);
        let mut rgba = gpu.render(&scene, camera, size)?;
        gif.push(&mut rgba).map_err(|e| format!("cannot encode the GIF: {e}"))?;
    }
    progress(indices.len(), indices.len());
    let count = gif.len();
    let bytes = gif.finish().map_err(|e| format!("cannot encode the GIF: {e}"))?;
    solver::io::write_atomic(path, &bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(count)
}

#[cfg(test)]
mod tests {
    #[test]
    fn long_runs_are_thinned_evenly_to_the_most_pictures() {
        assert_eq!(super::picture_indices(3), vec![0, 1, 2]);
        let many = super::picture_indices(400);
        assert_eq!(many.len(), super::MAX_PICTURES);
        assert_eq!((many[0], many[many.len() - 1]), (0, 399));
        assert!(many.windows(2).all(|w| (3..=4).contains(&(w[1] - w[0]))), "{many:?}");
    }
}
