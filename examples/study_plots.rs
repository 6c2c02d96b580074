//! The plots of the modulus study (`docs/validation/paper_modulus.md`, issue 17), from the
//! folders that `fdem run --replicas` and `fdem ensemble` wrote:
//!
//! - `bands OUT.png TITLE LABEL=CURVE.csv ...`: the mean curves of several cells, each with its
//!   band mean ± SE (the `NAME_curve.csv` of `fdem ensemble`: strain, mean, sd, se, n), on one
//!   chart; strain as %, stress in MPa.
//! - `pareto OUT.png OUT.csv NAME REF_DIR LABEL=DIR ...`: run time against error. For every cell
//!   DIR and seed s, the error of its modulus against the reference cell's on the same packing,
//!   relative to the reference's mean, e_s = (M_s − M_ref,s) / M̄_ref (a packing whose reference
//!   modulus is near zero would make M_ref,s a useless divisor), with M read from `DIR/NAME.csv`
//!   (an `fdem ensemble --name NAME` table: the same window and wall for every cell). Per cell: the mean
//!   of e_s ± its standard error (the bias), the root mean square of e_s (how far one run lands
//!   from the reference, bias and scatter together: the chart's y axis) and the run time of one
//!   replica (the x axis, logarithmic): its work, the triangle-steps Σ steps × triangles over its
//!   stages (from each `summary.json`), at the median rate (triangle-steps per wall second) of
//!   all the replicas drawn, since on a shared host the measured time of one run drifts by up to
//!   2 × while its work does not (the measured mean is in the CSV too). A cell is on the Pareto
//!   front when no cheaper cell has a smaller RMS error. The reference itself is drawn at its
//!   own time with error 0.
//!
//! `cargo run --release --example study_plots -- pareto out/pareto.png out/pareto.csv w_top \
//!     out/ref "v = 0.1 m/s=out/base" "v = 0.2 m/s=out/v02"`

use plotters::prelude::*;
use std::collections::BTreeMap;
use std::process::ExitCode;

#[path = "common/plotting.rs"]
mod plotting;

const SIZE: (u32, u32) = (900, 600);

/// Distinct, dark enough on white: the cells' colours in order.
const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 90, 200),
    RGBColor(210, 40, 40),
    RGBColor(20, 140, 50),
    RGBColor(150, 50, 170),
    RGBColor(230, 120, 0),
    RGBColor(0, 140, 140),
    RGBColor(40, 40, 40),
    RGBColor(140, 90, 40),
];

fn numbers(line: &str) -> Vec<f64> {
    line.split(',')
        .map(|f| f.trim().parse().unwrap_or(f64::NAN))
        .collect()
}

/// (strain, mean, se) rows of an `fdem ensemble` curve CSV.
fn read_curve(path: &str) -> Result<Vec<(f64, f64, f64)>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let rows: Vec<(f64, f64, f64)> = text
        .lines()
        .skip(1)
        .map(numbers)
        .filter(|r| r.len() >= 4 && r[..4].iter().all(|v| v.is_finite()))
        .map(|r| (r[0], r[1], r[3]))
        .collect();
    if rows.is_empty() {
        return Err(format!("{path}: no rows of strain,mean,sd,se"));
    }
    Ok(rows)
}

/// Seed → constrained modulus from an `fdem ensemble` table (`seed,folder,...` rows).
fn read_moduli(path: &str) -> Result<BTreeMap<u64, f64>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = head
        .iter()
        .position(|h| *h == "constrained_modulus")
        .ok_or(format!("{path}: no constrained_modulus column"))?;
    let mut out = BTreeMap::new();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        if let (Ok(seed), Some(m)) = (f[0].parse::<u64>(), f.get(col)) {
            if let Ok(m) = m.parse::<f64>() {
                out.insert(seed, m);
            }
        }
    }
    Ok(out)
}

/// One replica's cost: its triangle-steps (Σ over stages of steps × triangles) and its wall
/// seconds.
type Cost = (f64, f64);

/// The costs of the replicas under `dir` (its `seed_*/summary.json`).
fn replica_costs(dir: &str) -> Result<Vec<Cost>, String> {
    let mut costs = Vec::new();
    let entries = std::fs::read_dir(dir).map_err(|e| format!("{dir}: {e}"))?;
    for e in entries.flatten() {
        let path = e.path().join("summary.json");
        let Ok(text) = std::fs::read_to_string(&path) else {
            continue;
        };
        let v: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        let (Some(tris), Some(wall)) = (v["triangles"].as_f64(), v["total_wall_seconds"].as_f64())
        else {
            continue;
        };
        let steps: f64 = v["stages"]
            .as_array()
            .map_or(0.0, |a| a.iter().filter_map(|s| s["steps"].as_f64()).sum());
        costs.push((steps * tris, wall));
    }
    if costs.is_empty() {
        return Err(format!(
            "{dir}: no replica summary with triangles and total_wall_seconds"
        ));
    }
    Ok(costs)
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = v.fold((0.0, 0.0), |(s, n), x| (s + x, n + 1.0));
    sum / n
}

/// One cell of the Pareto chart.
struct Cell {
    label: String,
    /// Mean triangle-steps of one replica.
    work: f64,
    /// Mean wall seconds of one replica as measured (noisy on a shared host).
    seconds: f64,
    /// `work` at the median rate of all the cells' replicas, in minutes.
    minutes: f64,
    n: usize,
    bias: f64,
    se: f64,
    rms: f64,
}

/// The cell `dir` against `reference` (seed → modulus); its rates (triangle-steps per second
/// of each replica) are appended to `rates`.
fn cell(
    label: &str,
    dir: &str,
    name: &str,
    reference: &BTreeMap<u64, f64>,
    rates: &mut Vec<f64>,
) -> Result<Cell, String> {
    let m = read_moduli(&format!("{dir}/{name}.csv"))?;
    let scale = mean(reference.values().copied());
    let e: Vec<f64> = m
        .iter()
        .filter_map(|(s, v)| reference.get(s).map(|r| (v - r) / scale))
        .collect();
    if e.len() < 2 {
        return Err(format!(
            "{dir}: fewer than 2 seeds shared with the reference"
        ));
    }
    let n = e.len() as f64;
    let bias = e.iter().sum::<f64>() / n;
    let var = e.iter().map(|x| (x - bias).powi(2)).sum::<f64>() / (n - 1.0);
    let costs = replica_costs(dir)?;
    rates.extend(costs.iter().map(|c| c.0 / c.1));
    Ok(Cell {
        label: label.into(),
        work: mean(costs.iter().map(|c| c.0)),
        seconds: mean(costs.iter().map(|c| c.1)),
        minutes: 0.0,
        n: e.len(),
        bias,
        se: (var / n).sqrt(),
        rms: (e.iter().map(|x| x * x).sum::<f64>() / n).sqrt(),
    })
}

/// Indices of the cells on the front: sorted by time, each with a smaller RMS than all cheaper.
fn front(cells: &[Cell]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..cells.len()).collect();
    order.sort_by(|&a, &b| cells[a].minutes.total_cmp(&cells[b].minutes));
    let mut best = f64::INFINITY;
    let mut out = Vec::new();
    for i in order {
        if cells[i].rms < best {
            best = cells[i].rms;
            out.push(i);
        }
    }
    out
}

fn labelled(arg: &str) -> Result<(&str, &str), String> {
    arg.rsplit_once('=')
        .ok_or(format!("'{arg}': expected LABEL=PATH"))
}

fn pareto(args: &[String]) -> Result<(), String> {
    let [png, csv, name, ref_dir, rest @ ..] = args else {
        return Err("pareto OUT.png OUT.csv NAME REF_DIR LABEL=DIR ...".into());
    };
    let reference = read_moduli(&format!("{ref_dir}/{name}.csv"))?;
    let mut rates = Vec::new();
    let mut cells = vec![cell("reference", ref_dir, name, &reference, &mut rates)?];
    for a in rest {
        let (label, dir) = labelled(a)?;
        cells.push(cell(label, dir, name, &reference, &mut rates)?);
    }
    // run time from the work at one rate: the shared host's speed drifts, the work does not
    rates.sort_by(f64::total_cmp);
    let rate = rates[rates.len() / 2];
    for c in &mut cells {
        c.minutes = c.work / rate / 60.0;
    }
    println!(
        "median rate {rate:.3e} triangle-steps/s over {} replicas",
        rates.len()
    );
    let on_front = front(&cells);
    let mut table = String::from(
        "label,triangle_steps,minutes_at_median_rate,measured_seconds,n,bias,bias_se,rms_error,on_front\n",
    );
    for (i, c) in cells.iter().enumerate() {
        let f = on_front.contains(&i);
        table += &format!(
            "{},{:.4e},{:.3},{:.1},{},{:.5},{:.5},{:.5},{f}\n",
            c.label, c.work, c.minutes, c.seconds, c.n, c.bias, c.se, c.rms
        );
        println!(
            "{:<28} {:>7.2} min  bias {:+6.1} % ± {:4.1}  rms {:5.1} %{}",
            c.label,
            c.minutes,
            100.0 * c.bias,
            100.0 * c.se,
            100.0 * c.rms,
            if f { "  front" } else { "" }
        );
    }
    std::fs::write(csv, table).map_err(|e| format!("{csv}: {e}"))?;
    draw_pareto(png, &cells, &on_front)
}

fn draw_pareto(path: &str, cells: &[Cell], on_front: &[usize]) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("{path}: {e}");
    plotting::register_font();
    let tmin = cells
        .iter()
        .map(|c| c.minutes)
        .fold(f64::INFINITY, f64::min);
    let tmax = cells.iter().map(|c| c.minutes).fold(0.0, f64::max);
    let ymax = cells.iter().map(|c| c.rms).fold(0.0, f64::max) * 100.0 * 1.15 + 1.0;
    let mut rgb = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "Modulus error against run time (5 packings each)",
                ("sans-serif", 24),
            )
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d((tmin / 1.5..tmax * 1.5).log_scale(), 0.0..ymax)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc("Run time of one replica, one core, at the median rate (min)")
            .y_desc("RMS error of the modulus (% of the reference)")
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 18))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| err(&e))?;
        let line: Vec<(f64, f64)> = on_front
            .iter()
            .map(|&i| (cells[i].minutes, 100.0 * cells[i].rms))
            .collect();
        chart
            .draw_series(LineSeries::new(line, RED.stroke_width(2)))
            .map_err(|e| err(&e))?
            .label("Pareto front")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], RED.stroke_width(2)));
        for (i, c) in cells.iter().enumerate() {
            let colour = if on_front.contains(&i) { RED } else { BLUE };
            let p = (c.minutes, 100.0 * c.rms);
            chart
                .draw_series(std::iter::once(Circle::new(p, 5, colour.filled())))
                .map_err(|e| err(&e))?;
            let text = EmptyElement::at(p)
                + Text::new(c.label.clone(), (7, -16), ("sans-serif", 14).into_font());
            chart
                .draw_series(std::iter::once(text))
                .map_err(|e| err(&e))?;
        }
        plotting::legend(&mut chart, SeriesLabelPosition::UpperRight).map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    plotting::write_png(path, &rgb, SIZE)
}

fn bands(args: &[String]) -> Result<(), String> {
    let [png, title, rest @ ..] = args else {
        return Err("bands OUT.png TITLE LABEL=CURVE.csv ...".into());
    };
    let mut curves = Vec::new();
    for a in rest {
        let (label, path) = labelled(a)?;
        curves.push((label.to_string(), read_curve(path)?));
    }
    if curves.is_empty() {
        return Err("bands: no LABEL=CURVE.csv".into());
    }
    let err = |e: &dyn std::fmt::Display| format!("{png}: {e}");
    plotting::register_font();
    let all = || curves.iter().flat_map(|c| c.1.iter());
    let xmax = all().map(|r| r.0).fold(0.0, f64::max) * 100.0;
    let ymax = all().map(|r| r.1 + r.2).fold(0.0, f64::max) * 1e-6 * 1.05;
    let ymin = all().map(|r| r.1 - r.2).fold(0.0, f64::min) * 1e-6;
    let mut rgb = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title.as_str(), ("sans-serif", 24))
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..xmax.max(1e-9), ymin..ymax.max(1e-9))
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc("Axial strain (%)")
            .y_desc("Axial stress (MPa): mean ± SE")
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 18))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| err(&e))?;
        for (i, (label, rows)) in curves.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            let at = |r: &(f64, f64, f64), s: f64| (r.0 * 100.0, (r.1 + s * r.2) * 1e-6);
            let outline: Vec<(f64, f64)> = rows
                .iter()
                .map(|r| at(r, 1.0))
                .chain(rows.iter().rev().map(|r| at(r, -1.0)))
                .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(
                    outline,
                    colour.mix(0.25).filled(),
                )))
                .map_err(|e| err(&e))?;
            chart
                .draw_series(LineSeries::new(
                    rows.iter().map(|r| at(r, 0.0)),
                    colour.stroke_width(2),
                ))
                .map_err(|e| err(&e))?
                .label(label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        plotting::legend(&mut chart, SeriesLabelPosition::UpperLeft).map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    plotting::write_png(png, &rgb, SIZE)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.split_first() {
        Some((mode, rest)) if mode == "pareto" => pareto(rest),
        Some((mode, rest)) if mode == "bands" => bands(rest),
        _ => Err(
            "usage: study_plots pareto ... | study_plots bands ... (see the file's head)".into(),
        ),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
