//! `porl scaling`: the n-room family's flat and decomposed table sizes for
//! n = 1, 2, 4, …, by the exact analysis, against the paper's `100n` and
//! `400 + 8n`; printed as a table and drawn as an SVG plot.

use std::path::Path;
use std::time::Instant;

use miette::Result;
use plotters::prelude::*;
use porl::decompose::{decompose, Choice};
use serde::Serialize;

use crate::args::{ScalingArgs, StatsFormat};

/// One n of the family.
#[derive(Serialize)]
struct Row {
    n: u32,
    /// Grid of rooms, columns × rows.
    layout: String,
    ring: bool,
    flat: u64,
    abstract_states: u64,
    root: u64,
    subtasks: u64,
    total: u64,
    /// The paper's `400 + 8n`.
    paper: u64,
    hexq: Option<u64>,
    /// With `--timings`: milliseconds to parse, check and lower the text.
    #[serde(skip_serializing_if = "Option::is_none")]
    front_end_ms: Option<f64>,
    /// With `--timings`: milliseconds of `decompose` (exact analysis, the
    /// hierarchy and HEXQ's accounting).
    #[serde(skip_serializing_if = "Option::is_none")]
    decompose_ms: Option<f64>,
}

fn measure(n: u32, max_states: u64, timings: bool) -> Result<Row> {
    let layout = porl::generate::rooms_layout(n)?;
    let src = porl::generate::rooms_domain(n)?;
    let name = format!("rooms_{n}.dom");
    let t0 = Instant::now();
    let cm = porl::compile(&name, &src, &[]).map_err(miette::Report::new)?;
    let t1 = Instant::now();
    let ctx = super::limits(max_states, None);
    let h = decompose(&cm, Choice::Exact, &ctx)?;
    let t2 = Instant::now();
    let hexq = porl::baseline::hexq::hexq(&cm, &h.projections, &ctx)?;
    let ms = |d: std::time::Duration| timings.then_some(d.as_secs_f64() * 1000.0);
    let s = &h.stats;
    Ok(Row {
        n,
        layout: format!("{} x {}", layout.cols, layout.rows),
        ring: layout.ring,
        flat: s.flat_entries,
        abstract_states: s.abstract_states,
        root: s.root_entries,
        subtasks: s.subtask_entries,
        total: s.total_entries,
        paper: 400 + 8 * u64::from(n),
        hexq: Some(hexq.total_entries),
        front_end_ms: ms(t1 - t0),
        decompose_ms: ms(t2 - t1),
    })
}

pub fn run(a: ScalingArgs) -> Result<()> {
    super::output::preflight(a.svg.as_deref())?;
    let mut rows = Vec::new();
    let mut n = 1u32;
    while n <= a.max_n {
        rows.push(measure(n, a.max_states, a.timings)?);
        n = match n.checked_mul(2) {
            Some(m) => m,
            None => break,
        };
    }
    if let Some(path) = &a.svg {
        plot(&rows, path)?;
    }
    let out = match a.format {
        StatsFormat::Json => {
            let mut s = serde_json::to_string_pretty(&rows).expect("rows serialize");
            s.push('\n');
            s
        }
        StatsFormat::Text => table(&rows),
    };
    super::emit(None, &out)
}

fn table(rows: &[Row]) -> String {
    let timings = rows.iter().any(|r| r.front_end_ms.is_some());
    let mut out = format!(
        "{:>5} {:>8} {:>5} {:>9} {:>7} {:>7} {:>9} {:>9} {:>9} {:>8} {:>9}",
        "n",
        "rooms",
        "ring",
        "flat 100n",
        "|S|",
        "root",
        "subtasks",
        "total",
        "400+8n",
        "Tot%",
        "HEXQ"
    );
    if timings {
        out.push_str(&format!(" {:>13} {:>13}", "front end ms", "decompose ms"));
    }
    out.push('\n');
    for r in rows {
        out.push_str(&format!(
            "{:>5} {:>8} {:>5} {:>9} {:>7} {:>7} {:>9} {:>9} {:>9} {:>8.2} {:>9}",
            r.n,
            r.layout,
            if r.ring { "yes" } else { "no" },
            r.flat,
            r.abstract_states,
            r.root,
            r.subtasks,
            r.total,
            r.paper,
            100.0 * r.total as f64 / r.flat as f64,
            r.hexq.map_or("-".to_string(), |h| h.to_string()),
        ));
        if let (Some(f), Some(d)) = (r.front_end_ms, r.decompose_ms) {
            out.push_str(&format!(" {f:>13.1} {d:>13.1}"));
        }
        out.push('\n');
    }
    out
}

/// A plotted line: label, points, colour, dashed.
type Line<'a> = (&'a str, &'a Vec<(f64, f64)>, RGBColor, bool);

/// Log-log plot of flat, paper and porl totals (and HEXQ's, when known).
fn plot(rows: &[Row], path: &Path) -> Result<()> {
    let err = |e: &dyn std::fmt::Display| super::error::CliError::Draw {
        what: path.display().to_string(),
        why: e.to_string(),
    };
    let max_n = rows.iter().map(|r| r.n).max().unwrap_or(1).max(2) as f64;
    let max_y = rows
        .iter()
        .flat_map(|r| [r.flat, r.total, r.paper, r.hexq.unwrap_or(0)])
        .max()
        .unwrap_or(1) as f64;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "n rooms of 5x5: table entries, flat vs decomposed",
                ("sans-serif", 20),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(
                (1.0f64..max_n).log_scale(),
                (50.0f64..max_y * 1.5).log_scale(),
            )
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc("n (rooms)")
            .y_desc("table entries")
            .x_label_formatter(&|x| format!("{}", x.round() as u64))
            .y_label_formatter(&|y| format!("{}", y.round() as u64))
            .draw()
            .map_err(|e| err(&e))?;
        let series = |f: &dyn Fn(&Row) -> Option<u64>| -> Vec<(f64, f64)> {
            rows.iter()
                .filter_map(|r| f(r).map(|v| (r.n as f64, v as f64)))
                .collect()
        };
        let flat = series(&|r| Some(r.flat));
        let paper = series(&|r| Some(r.paper));
        let porl = series(&|r| Some(r.total));
        let hexq = series(&|r| r.hexq);
        // Drawn in this order; the paper's line last and dashed, since porl's
        // total lies one entry above it from n = 4 on.
        let lines: [Line; 4] = [
            ("flat: 100n", &flat, RGBColor(200, 60, 40), false),
            ("HEXQ", &hexq, RGBColor(40, 150, 60), false),
            ("porl (exact analysis)", &porl, RGBColor(30, 90, 200), false),
            ("paper: 400 + 8n", &paper, RGBColor(0, 0, 0), true),
        ];
        for (label, pts, color, dashed) in lines {
            if pts.is_empty() {
                continue;
            }
            let style = ShapeStyle::from(&color).stroke_width(if dashed { 1 } else { 2 });
            let drawn = if dashed {
                chart.draw_series(DashedLineSeries::new(pts.iter().copied(), 6, 4, style))
            } else {
                chart.draw_series(LineSeries::new(pts.iter().copied(), style))
            };
            drawn
                .map_err(|e| err(&e))?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            if !dashed {
                chart
                    .draw_series(
                        pts.iter()
                            .map(|&p| Circle::new(p, 3, ShapeStyle::from(&color).filled())),
                    )
                    .map_err(|e| err(&e))?;
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    super::emit(Some(path), &svg)
}
