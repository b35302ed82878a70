//! Learning curves as an SVG, drawn by plotters: the mean return over runs
//! against primitive steps, a min–max band across runs, and the optimum as
//! a horizontal line.

use plotters::prelude::*;

use porl::learn::curve::Point;

/// One curve to draw.
pub struct Series<'a> {
    pub label: String,
    pub points: &'a [Point],
}

/// What to draw.
pub struct Figure<'a> {
    pub title: String,
    pub series: Vec<Series<'a>>,
    /// The optimal mean return at the start distribution, if known.
    pub optimum: Option<f64>,
    pub log_x: bool,
    /// A note printed under the title (e.g. why the optimum is missing).
    pub note: Option<String>,
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x8c, 0x56, 0x4b),
];

/// The figure as an SVG document.
pub fn svg(fig: &Figure) -> Result<String, String> {
    let mut out = String::new();
    draw(fig, &mut out).map_err(|e| format!("cannot draw the plot: {e}"))?;
    Ok(out)
}

fn draw(fig: &Figure, out: &mut String) -> Result<(), Box<dyn std::error::Error>> {
    let pts = || fig.series.iter().flat_map(|s| s.points.iter());
    let x_lo = pts().map(|p| p.steps).fold(f64::INFINITY, f64::min);
    let x_hi = pts().map(|p| p.steps).fold(f64::NEG_INFINITY, f64::max);
    let (x_lo, x_hi) = if x_lo.is_finite() && x_hi > x_lo {
        (x_lo, x_hi)
    } else {
        (1.0, 10.0)
    };
    let mut y_lo = pts().map(|p| p.min).fold(f64::INFINITY, f64::min);
    let mut y_hi = pts().map(|p| p.max).fold(f64::NEG_INFINITY, f64::max);
    if let Some(o) = fig.optimum {
        y_lo = y_lo.min(o);
        y_hi = y_hi.max(o);
    }
    if !(y_lo.is_finite() && y_hi.is_finite()) {
        (y_lo, y_hi) = (-1.0, 1.0);
    }
    let pad = ((y_hi - y_lo) * 0.05).max(1.0);
    let (y_lo, y_hi) = (y_lo - pad, y_hi + pad);

    let root = SVGBackend::with_string(out, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let caption = match &fig.note {
        Some(n) => format!("{} ({n})", fig.title),
        None => fig.title.clone(),
    };
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(caption, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(64);
    macro_rules! body {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc("primitive steps (exploration included)")
                .y_desc("return per episode (mean over runs)")
                .x_label_formatter(&|x| format!("{:.0e}", x))
                .draw()?;
            for (k, s) in fig.series.iter().enumerate() {
                let c = COLOURS[k % COLOURS.len()];
                if s.points.len() > 1 {
                    let mut band: Vec<(f64, f64)> =
                        s.points.iter().map(|p| (p.steps, p.max)).collect();
                    band.extend(s.points.iter().rev().map(|p| (p.steps, p.min)));
                    chart.draw_series(std::iter::once(Polygon::new(band, c.mix(0.18).filled())))?;
                }
                chart
                    .draw_series(LineSeries::new(
                        s.points.iter().map(|p| (p.steps, p.mean)),
                        c.stroke_width(2),
                    ))?
                    .label(s.label.clone())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                    });
            }
            if let Some(o) = fig.optimum {
                chart
                    .draw_series(LineSeries::new(
                        vec![(x_lo, o), (x_hi, o)],
                        BLACK.stroke_width(1),
                    ))?
                    .label(format!("optimum {o:.2} (flat value iteration)"))
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()?;
        }};
    }
    if fig.log_x {
        body!(builder.build_cartesian_2d((x_lo..x_hi).log_scale(), y_lo..y_hi)?);
    } else {
        body!(builder.build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)?);
    }
    root.present()?;
    Ok(())
}
