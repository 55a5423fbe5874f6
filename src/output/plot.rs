//! PNG line plots with plotters' bitmap backend and an embedded font (DejaVu Sans,
//! assets/fonts/, Bitstream Vera licence: see assets/fonts/LICENSE-DejaVu.txt).

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::FontStyle;

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn register() {
    REGISTER.call_once(|| {
        // The bytes are a valid TrueType font checked in with the crate.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

fn range(v: &[f64]) -> (f64, f64) {
    let lo = v.iter().cloned().fold(f64::INFINITY, f64::min).min(0.0);
    let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let hi = if hi.is_finite() && hi > lo {
        hi
    } else {
        lo + 1.0
    };
    (lo, hi + 0.05 * (hi - lo))
}

/// Plots `left` (red, left axis) and `right` (blue, right axis) against `x` into a PNG of
/// 1000 x 650 pixels.
#[allow(clippy::too_many_arguments)]
pub fn two_axes(
    path: &Path,
    title: &str,
    x: &[f64],
    x_label: &str,
    left: &[f64],
    left_label: &str,
    right: &[f64],
    right_label: &str,
) -> Result<(), String> {
    register();
    let err = |e: &dyn std::fmt::Display| format!("plot {}: {e}", path.display());
    let root = BitMapBackend::new(path, (1000, 650)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (x0, x1) = range(x);
    let (l0, l1) = range(left);
    let (r0, r1) = range(right);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(75)
        .right_y_label_area_size(75)
        .build_cartesian_2d(x0..x1, l0..l1)
        .map_err(|e| err(&e))?
        .set_secondary_coord(x0..x1, r0..r1);
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(left_label)
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(|e| err(&e))?;
    chart
        .configure_secondary_axes()
        .y_desc(right_label)
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(|e| err(&e))?;
    chart
        .draw_series(LineSeries::new(
            x.iter().cloned().zip(left.iter().cloned()),
            RED.stroke_width(2),
        ))
        .map_err(|e| err(&e))?
        .label(left_label)
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
    chart
        .draw_secondary_series(LineSeries::new(
            x.iter().cloned().zip(right.iter().cloned()),
            BLUE.stroke_width(2),
        ))
        .map_err(|e| err(&e))?
        .label(right_label)
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
