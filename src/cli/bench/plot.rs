//! The SVG plot of `quatflux bench`: throughput against size.

use anyhow::{Result, bail};

use super::Record;

/// Throughput against size, one panel per operation, one line per backend, the ceilings as
/// horizontal lines, the hardware in the title (SVG).
pub fn plot(
    path: &std::path::Path,
    records: &[Record],
    title: &str,
    copy: f64,
    ceilings: Option<(f64, f64)>,
) -> Result<()> {
    use plotters::prelude::*;
    let e = |err: &dyn std::fmt::Display| anyhow::anyhow!("plotting {}: {err}", path.display());
    let mut ops: Vec<&str> = Vec::new();
    for r in records {
        if !ops.contains(&r.op.as_str()) {
            ops.push(&r.op);
        }
    }
    if ops.is_empty() {
        bail!("--plot: no records to plot");
    }
    let rows = ops.len().div_ceil(2);
    let root = SVGBackend::new(path, (1100, 80 + 280 * rows as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let root = root.titled(title, ("sans-serif", 18)).map_err(|x| e(&x))?;
    let panels = root.split_evenly((rows, 2));
    let (nmin, nmax) = records.iter().fold((f64::MAX, 0.0f64), |(a, b), r| {
        (a.min(r.n as f64), b.max(r.n as f64))
    });
    let (nmin, nmax) = if nmin >= nmax {
        (nmin / 2.0, nmax * 2.0)
    } else {
        (nmin, nmax)
    };
    let mut lines = vec![("host copy", copy, BLUE.mix(0.5))];
    if let Some((device_copy, transfer)) = ceilings {
        lines.push(("device copy", device_copy, MAGENTA.mix(0.5)));
        lines.push(("host<->device", transfer, RED.mix(0.5)));
    }
    for (i, (panel, op)) in panels.iter().zip(&ops).enumerate() {
        let mine: Vec<&Record> = records.iter().filter(|r| r.op == *op).collect();
        let top = mine
            .iter()
            .map(|r| r.gb_per_s)
            .chain(lines.iter().map(|l| l.1))
            .fold(0.0f64, f64::max)
            * 2.0;
        let bottom = mine
            .iter()
            .map(|r| r.gb_per_s)
            .fold(f64::MAX, f64::min)
            .min(top / 100.0)
            / 2.0;
        let mut chart = ChartBuilder::on(panel)
            .caption(*op, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(
                (nmin..nmax).log_scale(),
                (bottom.max(1e-6)..top).log_scale(),
            )
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc("rows")
            .y_desc("GB/s")
            .x_label_formatter(&|x| format!("{}", *x as u64))
            .y_label_formatter(&|y| format!("{y}"))
            .draw()
            .map_err(|x| e(&x))?;
        for (name, value, style) in &lines {
            chart
                .draw_series(LineSeries::new(
                    [(nmin, *value), (nmax, *value)],
                    style.stroke_width(1),
                ))
                .map_err(|x| e(&x))?
                .label(format!("{name} {value:.1} GB/s"))
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], *style));
        }
        for (backend, color) in [("cpu", BLUE), ("gpu", RED)] {
            let points: Vec<(f64, f64)> = mine
                .iter()
                .filter(|r| r.backend == backend)
                .map(|r| (r.n as f64, r.gb_per_s))
                .collect();
            if points.is_empty() {
                continue;
            }
            chart
                .draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))
                .map_err(|x| e(&x))?
                .label(backend)
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 16, y)], color.stroke_width(2))
                });
            chart
                .draw_series(points.iter().map(|p| Circle::new(*p, 3, color.filled())))
                .map_err(|x| e(&x))?;
        }
        // One legend, in the first panel: the lines and colours are the same in every panel.
        if i > 0 {
            continue;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 11))
            .draw()
            .map_err(|x| e(&x))?;
    }
    root.present().map_err(|x| e(&x))?;
    Ok(())
}
