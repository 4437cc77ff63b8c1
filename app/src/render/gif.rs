//! Animated GIFs through the `gif` crate: pictures quantised one by one
//! (NeuQuant, speed 10), looping, 10 pictures per second. Shared by
//! `spgcrack shot --gif` and the explorer's Export GIF.

/// An animated GIF being encoded in memory.
pub struct GifFrames {
    encoder: gif::Encoder<Vec<u8>>,
    size: (u16, u16),
    count: usize,
}

impl GifFrames {
    /// An empty animation of `w` x `h` pixels.
    pub fn new(w: u16, h: u16) -> Self {
        // A Vec never fails to take the header.
        let mut encoder = gif::Encoder::new(Vec::new(), w, h, &[]).expect("GIF header into memory");
        let _ = encoder.set_repeat(gif::Repeat::Infinite);
        GifFrames { encoder, size: (w, h), count: 0 }
    }

    /// Appends a picture of tightly packed RGBA rows `rgba` (changed in place
    /// by the quantiser), shown for a tenth of a second.
    pub fn push(&mut self, rgba: &mut [u8]) -> Result<(), gif::EncodingError> {
        let mut frame = gif::Frame::from_rgba_speed(self.size.0, self.size.1, rgba, 10);
        frame.delay = 10;
        self.count += 1;
        self.encoder.write_frame(&frame)
    }

    /// Pictures so far.
    pub fn len(&self) -> usize {
        self.count
    }

    /// Whether no picture was pushed.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// The file's bytes.
    pub fn finish(self) -> std::io::Result<Vec<u8>> {
        self.encoder.into_inner()
    }
}
