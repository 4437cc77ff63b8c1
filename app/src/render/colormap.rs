//! Perceptual colormaps (viridis, turbo, and the diverging cool-warm), read from `assets/colormaps/*.csv`
//! (stops of position and sRGB colour) and interpolated linearly between stops.

/// A colormap the views offer.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Colormap {
    /// Perceptually uniform, colour-blind safe; dark blue to yellow.
    #[default]
    Viridis,
    /// High contrast rainbow-like map with a smooth lightness profile.
    Turbo,
    /// Diverging blue - grey - red (Moreland's cool-warm), for signed fields
    /// centred on 0.
    CoolWarm,
}

impl Colormap {
    /// Every map, for pickers.
    pub const ALL: [Colormap; 3] = [Colormap::Viridis, Colormap::Turbo, Colormap::CoolWarm];

    /// The map a field is shown with by default: cool-warm for a diverging one.
    pub fn for_field(field: solver::Field) -> Colormap {
        if field.diverging() { Colormap::CoolWarm } else { Colormap::Viridis }
    }

    /// Display name.
    pub fn name(self) -> &'static str {
        match self {
            Colormap::Viridis => "viridis",
            Colormap::Turbo => "turbo",
            Colormap::CoolWarm => "cool-warm",
        }
    }

    fn stops(self) -> &'static [(f32, [u8; 3])] {
        static VIRIDIS: std::sync::OnceLock<Vec<(f32, [u8; 3])>> = std::sync::OnceLock::new();
        static TURBO: std::sync::OnceLock<Vec<(f32, [u8; 3])>> = std::sync::OnceLock::new();
        static COOLWARM: std::sync::OnceLock<Vec<(f32, [u8; 3])>> = std::sync::OnceLock::new();
        match self {
            Colormap::Viridis => VIRIDIS.get_or_init(|| parse(include_str!("../../../assets/colormaps/viridis.csv"))),
            Colormap::Turbo => TURBO.get_or_init(|| parse(include_str!("../../../assets/colormaps/turbo.csv"))),
            Colormap::CoolWarm => {
                COOLWARM.get_or_init(|| parse(include_str!("../../../assets/colormaps/coolwarm.csv")))
            }
        }
    }

    /// The sRGB colour at `t` in [0, 1] (clamped; NaN maps to 0).
    pub fn sample(self, t: f32) -> [u8; 3] {
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        let stops = self.stops();
        let i = stops.partition_point(|s| s.0 <= t).clamp(1, stops.len() - 1);
        let (t0, c0) = stops[i - 1];
        let (t1, c1) = stops[i];
        let w = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
        [0, 1, 2].map(|k| (c0[k] as f32 + w * (c1[k] as f32 - c0[k] as f32)).round() as u8)
    }
}

/// Parses `position,r,g,b` lines; `#` starts a comment. The files are part of the
/// binary, and a test reads them, so a malformed line is a build-time bug.
fn parse(text: &str) -> Vec<(f32, [u8; 3])> {
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .filter_map(|l| {
            let v: Vec<&str> = l.split(',').map(str::trim).collect();
            let c = |i: usize| v.get(i).and_then(|s| s.parse::<u8>().ok());
            Some((v.first()?.parse().ok()?, [c(1)?, c(2)?, c(3)?]))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_ends_are_the_published_colours() {
        assert_eq!(Colormap::Viridis.sample(0.0), [0x44, 0x01, 0x54]);
        assert_eq!(Colormap::Viridis.sample(1.0), [0xfd, 0xe7, 0x25]);
        assert_eq!(Colormap::Viridis.sample(0.5), [0x21, 0x91, 0x8c]);
        assert_eq!(Colormap::Viridis.sample(f32::NAN), Colormap::Viridis.sample(0.0));
    }

    #[test]
    fn maps_parse_every_stop_and_lightness_rises_along_viridis() {
        assert_eq!(Colormap::Viridis.stops().len(), 9);
        assert_eq!(Colormap::Turbo.stops().len(), 17);
        assert_eq!(Colormap::CoolWarm.stops().len(), 17);
        let luma = |c: [u8; 3]| 0.2126 * c[0] as f32 + 0.7152 * c[1] as f32 + 0.0722 * c[2] as f32;
        let l: Vec<f32> = (0..=20).map(|i| luma(Colormap::Viridis.sample(i as f32 / 20.0))).collect();
        assert!(l.windows(2).all(|w| w[1] > w[0]), "{l:?}");
    }

    #[test]
    fn cool_warm_is_grey_at_its_centre_and_mirrors_its_lightness() {
        // Moreland (2009): (59, 76, 192) to (180, 4, 38) through (221, 221, 221).
        assert_eq!(Colormap::CoolWarm.sample(0.0), [59, 76, 192]);
        assert_eq!(Colormap::CoolWarm.sample(0.5), [221, 221, 221]);
        assert_eq!(Colormap::CoolWarm.sample(1.0), [180, 4, 38]);
        let luma = |c: [u8; 3]| 0.2126 * c[0] as f32 + 0.7152 * c[1] as f32 + 0.0722 * c[2] as f32;
        for i in 1..8 {
            let t = i as f32 / 16.0;
            let (a, b) = (luma(Colormap::CoolWarm.sample(0.5 - t)), luma(Colormap::CoolWarm.sample(0.5 + t)));
            assert!((a - b).abs() < 25.0, "{t}: {a} vs {b}");
            assert!(a < luma(Colormap::CoolWarm.sample(0.5)), "darker away from the centre");
        }
    }
}
