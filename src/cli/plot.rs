//! PNG line plots with plotters' bitmap backend and an embedded font (DejaVu Sans,
//! assets/fonts/, Bitstream Vera licence: see assets/fonts/LICENSE-DejaVu.txt).

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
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

/// The error text of a failed plot of `path`.
fn failed(path: &Path) -> impl Fn(&dyn std::fmt::Display) -> String + '_ {
    move |e| format!("plot {}: {e}", path.display())
}

/// A white canvas of 1000 x 650 pixels for `path`, the font registered.
fn canvas(path: &Path) -> Result<DrawingArea<BitMapBackend<'_>, Shift>, String> {
    register();
    let root = BitMapBackend::new(path, (1000, 650)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| failed(path)(&e))?;
    Ok(root)
}

/// The chart builder every plot starts from: its title and the label areas.
fn chart_builder<'a, 'b, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    title: impl Into<String>,
    title_size: u32,
) -> ChartBuilder<'a, 'b, DB> {
    let mut b = ChartBuilder::on(root);
    b.caption(title.into(), ("sans-serif", title_size))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(75);
    b
}

/// The legend box of the series drawn with labels, at `position`.
fn legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    err: &dyn Fn(&dyn std::fmt::Display) -> String,
) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()
        .map_err(|e| err(&e))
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
    let err = failed(path);
    let root = canvas(path)?;
    let (x0, x1) = range(x);
    let (l0, l1) = range(left);
    let (r0, r1) = range(right);
    let mut chart = chart_builder(&root, title, 24)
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
    legend(&mut chart, SeriesLabelPosition::UpperLeft, &err)?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// Scatter plot of named point sets (one colour each) against a logarithmic x axis, into a
/// PNG of 1000 x 650 pixels: the fidelity trade's error against wall time.
pub fn scatter_log_x(
    path: &Path,
    title: &str,
    series: &[(String, Vec<(f64, f64)>)],
    x_label: &str,
    y_label: &str,
) -> Result<(), String> {
    let err = failed(path);
    let root = canvas(path)?;
    let pts: Vec<(f64, f64)> = series.iter().flat_map(|s| s.1.iter().cloned()).collect();
    let xs: Vec<f64> = pts.iter().map(|p| p.0).filter(|x| *x > 0.0).collect();
    let x0 = xs.iter().cloned().fold(f64::INFINITY, f64::min);
    let x1 = xs.iter().cloned().fold(0.0, f64::max);
    let (x0, x1) = if x0.is_finite() && x1 > x0 {
        (x0 / 2.0, x1 * 2.0)
    } else {
        (1e-4, 1e3)
    };
    let ys: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let (y0, y1) = range(&ys);
    let mut chart = chart_builder(&root, title, 24)
        .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(|e| err(&e))?;
    let colours = [RED, BLUE, GREEN, MAGENTA, CYAN, BLACK];
    for (k, (name, p)) in series.iter().enumerate() {
        let c = colours[k % colours.len()];
        chart
            .draw_series(
                p.iter()
                    .filter(|q| q.0 > 0.0)
                    .map(move |&q| Circle::new(q, 6, c.filled())),
            )
            .map_err(|e| err(&e))?
            .label(name.as_str())
            .legend(move |(x, y)| Circle::new((x + 10, y), 6, c.filled()));
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight, &err)?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

const COLOURS: [RGBColor; 6] = [BLACK, RED, BLUE, GREEN, MAGENTA, CYAN];

/// Named curves (one colour each) against a shared x axis, overlaid into a PNG of
/// 1000 x 650 pixels: the study's four slopes on one figure.
pub fn overlaid(
    path: &Path,
    title: &str,
    series: &[(String, Vec<(f64, f64)>)],
    x_label: &str,
    y_label: &str,
) -> Result<(), String> {
    let err = failed(path);
    let root = canvas(path)?;
    let xs: Vec<f64> = series
        .iter()
        .flat_map(|s| s.1.iter().map(|p| p.0))
        .collect();
    let ys: Vec<f64> = series
        .iter()
        .flat_map(|s| s.1.iter().map(|p| p.1))
        .collect();
    let (x0, x1) = range(&xs);
    // A signed curve keeps its negative side: the range of its values, not from zero.
    let lo = ys.iter().cloned().fold(f64::INFINITY, f64::min);
    let (y0, y1) = range(&ys);
    let y0 = if lo.is_finite() && lo < 0.0 {
        lo - 0.05 * (y1 - lo)
    } else {
        y0
    };
    let mut chart = chart_builder(&root, title, 24)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(|e| err(&e))?;
    for (k, (name, p)) in series.iter().enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        chart
            .draw_series(LineSeries::new(p.iter().cloned(), c.stroke_width(2)))
            .map_err(|e| err(&e))?
            .label(name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight, &err)?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// [`section`] titled with the slope and the time of the peak overload it was taken at.
pub fn section_at_peak(
    path: &Path,
    slope_deg: f64,
    s: &touchdown::landing::section::Section,
) -> Result<(), String> {
    section(
        path,
        &format!("{slope_deg} deg at the peak overload, t = {:.4} s", s.t_s),
        s,
    )
}

/// A vertical section of particles into a PNG of 1000 x 650 pixels: grains (brown) and the
/// buffer's particles (blue) as discs to scale, each moving grain's velocity as a red
/// segment, the fastest a footprint radius long (the scale said in the title), the
/// lander's origin a black cross.
pub fn section(
    path: &Path,
    title: &str,
    s: &touchdown::landing::section::Section,
) -> Result<(), String> {
    use touchdown::output::vtk::ParticleKind;
    let err = failed(path);
    let root = canvas(path)?;
    let r = s.pad_radius_m.max(1e-6);
    let reach = touchdown::landing::section::SECTION_HALF_LENGTH * r;
    let (x0, x1) = (s.lander_xz[0] - reach, s.lander_xz[0] + reach);
    let zs: Vec<f64> = s.particles.iter().map(|p| p.xz[1]).collect();
    let z_lo = zs.iter().cloned().fold(f64::INFINITY, f64::min);
    let z_hi = zs
        .iter()
        .cloned()
        .fold(f64::NEG_INFINITY, f64::max)
        .max(s.lander_xz[1]);
    let (z_lo, z_hi) = if z_lo.is_finite() && z_hi > z_lo {
        (z_lo - 0.05 * r, z_hi + 0.3 * r)
    } else {
        (-r, r)
    };
    let fastest = s.fastest_grain_mps();
    let per = if fastest > 0.0 { r / fastest } else { 0.0 };
    let mut chart = chart_builder(
        &root,
        format!("{title}; arrows {per:.3} m per m/s (fastest grain {fastest:.2} m/s)"),
        20,
    )
    .build_cartesian_2d(x0..x1, z_lo..z_hi)
    .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc("x, down the slope (m)")
        .y_desc("z (m)")
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(|e| err(&e))?;
    let px_per_m = 870.0 / (x1 - x0);
    let brown = RGBColor(170, 130, 80);
    chart
        .draw_series(s.particles.iter().map(|p| {
            let c = match p.kind {
                ParticleKind::Grain => brown,
                ParticleKind::Buffer => BLUE,
            };
            let px = (p.radius * px_per_m).round().max(1.0) as i32;
            Circle::new((p.xz[0], p.xz[1]), px, c.mix(0.6).filled())
        }))
        .map_err(|e| err(&e))?;
    chart
        .draw_series(
            s.particles
                .iter()
                .filter(|p| {
                    p.kind == ParticleKind::Grain && p.vel_xz[0].hypot(p.vel_xz[1]) > 0.05 * fastest
                })
                .map(|p| {
                    let tip = (p.xz[0] + per * p.vel_xz[0], p.xz[1] + per * p.vel_xz[1]);
                    PathElement::new(vec![(p.xz[0], p.xz[1]), tip], RED.stroke_width(1))
                }),
        )
        .map_err(|e| err(&e))?;
    chart
        .draw_series(std::iter::once(Cross::new(
            (s.lander_xz[0], s.lander_xz[1]),
            8,
            BLACK.stroke_width(2),
        )))
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
