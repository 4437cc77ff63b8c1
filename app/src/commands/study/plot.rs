//! Line plots of the studies: PNG files drawn with plotters, written atomically.

use anyhow::anyhow;
use plotters::prelude::*;
use std::path::Path;

/// The font the plots use (DejaVu Sans, assets/fonts, its licence beside it).
const FONT: &[u8] = include_bytes!("../../../../assets/fonts/DejaVuSans.ttf");

/// One curve of a plot.
pub struct Curve {
    /// Legend text.
    pub label: String,
    /// `(time in ms, value in the plot's unit)`.
    pub points: Vec<(f64, f64)>,
    /// A time (ms) marked by a dashed vertical line in the curve's colour.
    pub marker: Option<f64>,
}

/// Draws `curves` against time (ms) into a 1200 x 700 PNG at `path`, the legend
/// in the upper right above the curves.
pub fn plot(path: &Path, title: &str, y_desc: &str, curves: &[Curve]) -> anyhow::Result<()> {
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    let (w, h) = (1200u32, 700u32);
    let mut buf = vec![0u8; (w * h * 3) as usize];
    let (mut t1, mut f0, mut f1) = (0.0f64, 0.0f64, 0.0f64);
    for c in curves {
        for &(t, f) in &c.points {
            t1 = t1.max(t);
            f0 = f0.min(f);
            f1 = f1.max(f);
        }
    }
    let pad = 0.05 * (f1 - f0).max(1e-9);
    // Room above the curves for the legend.
    let top = f1 + (2.0 + 1.3 * curves.len() as f64) * pad;
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e:?}"))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 28))
            .margin(20)
            .x_label_area_size(60)
            .y_label_area_size(90)
            .build_cartesian_2d(0.0..t1.max(1e-9), (f0 - pad)..top)
            .map_err(|e| anyhow!("{e:?}"))?;
        chart
            .configure_mesh()
            .x_desc("time (ms)")
            .y_desc(y_desc)
            .label_style(("sans-serif", 18))
            .axis_desc_style(("sans-serif", 22))
            .draw()
            .map_err(|e| anyhow!("{e:?}"))?;
        let colors = [
            RGBColor(31, 119, 180),
            RGBColor(214, 39, 40),
            RGBColor(44, 160, 44),
            RGBColor(148, 103, 189),
            RGBColor(255, 127, 14),
            RGBColor(23, 190, 207),
        ];
        for (i, curve) in curves.iter().enumerate() {
            let c = colors[i % colors.len()];
            chart
                .draw_series(LineSeries::new(curve.points.iter().copied(), c.stroke_width(2)))
                .map_err(|e| anyhow!("{e:?}"))?
                .label(curve.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3)));
            if let Some(t) = curve.marker {
                let dashes = (0..40).map(|j| {
                    let y = |q: f64| f0 - pad + (top - f0 + pad) * q / 40.0;
                    PathElement::new(vec![(t, y(j as f64)), (t, y(j as f64 + 0.5))], c.stroke_width(1))
                });
                chart.draw_series(dashes).map_err(|e| anyhow!("{e:?}"))?;
            }
        }
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 20))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| anyhow!("{e:?}"))?;
        root.present().map_err(|e| anyhow!("{e:?}"))?;
    }
    let mut png_bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png_bytes, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.write_header()?.write_image_data(&buf)?;
    }
    solver::io::write_atomic(path, &png_bytes)?;
    Ok(())
}
