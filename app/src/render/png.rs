//! PNG encoding of RGBA pictures (screenshots, offscreen renders), on every target.

/// Encodes tightly packed RGBA rows of `size` pixels as PNG.
pub fn encode(size: [u32; 2], rgba: &[u8]) -> std::io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, size[0], size[1]);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(std::io::Error::other)?;
        w.write_image_data(rgba).map_err(std::io::Error::other)?;
    }
    Ok(bytes)
}
