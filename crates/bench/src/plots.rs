//! The benchmark's SVG plots: planning time against the number of cubicles, and a
//! scatter of plan length against time.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;

/// A line plot of planning time against c, one line per (config, d).
pub(crate) fn write_time_plot(path: &Path, points: &[(String, f64, usize, f64)]) -> Result<()> {
    let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for (label, _, c, t) in points {
        if !t.is_finite() {
            continue;
        }
        match series.iter_mut().find(|(l, _)| l == label) {
            Some((_, v)) => v.push((*c as f64, *t)),
            None => series.push((label.clone(), vec![(*c as f64, *t)])),
        }
    }
    std::fs::write(
        path,
        line_plot(
            "planning time (bfs, median) against c",
            "cubicles c",
            "time (s)",
            &series,
        ),
    )?;
    Ok(())
}

pub(crate) fn write_scatter(path: &Path, points: &[(String, f64, f64)]) -> Result<()> {
    let series = vec![(
        "willow config1".to_owned(),
        points
            .iter()
            .filter(|p| p.1.is_finite() && p.2.is_finite())
            .map(|p| (p.1, p.2))
            .collect(),
    )];
    std::fs::write(
        path,
        line_plot(
            "Willow: plan length against planning time",
            "time (s)",
            "plan length (m)",
            &series,
        ),
    )?;
    Ok(())
}

fn line_plot(
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> String {
    const COLOURS: [&str; 6] = [
        "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b",
    ];
    let (w, h, m) = (640.0, 400.0, 60.0);
    let all: Vec<(f64, f64)> = series.iter().flat_map(|(_, v)| v.iter().copied()).collect();
    let xmax = all.iter().map(|p| p.0).fold(0.0f64, f64::max).max(1e-9) * 1.05;
    let ymax = all.iter().map(|p| p.1).fold(0.0f64, f64::max).max(1e-9) * 1.1;
    let px = |x: f64| m + x / xmax * (w - 2.0 * m);
    let py = |y: f64| h - m - y / ymax * (h - 2.0 * m);
    let mut s = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12"><rect width="100%" height="100%" fill="white"/><text x="{}" y="20" text-anchor="middle" font-size="14">{title}</text>"#,
        w / 2.0
    );
    let _ = write!(
        s,
        r#"<line x1="{m}" y1="{}" x2="{}" y2="{}" stroke="black"/><line x1="{m}" y1="{m}" x2="{m}" y2="{}" stroke="black"/>"#,
        h - m,
        w - m,
        h - m,
        h - m
    );
    for i in 0..=4 {
        let (xv, yv) = (xmax * i as f64 / 4.0, ymax * i as f64 / 4.0);
        let _ = write!(
            s,
            r#"<text x="{:.1}" y="{}" text-anchor="middle">{xv:.2}</text><text x="{}" y="{:.1}" text-anchor="end">{yv:.2}</text>"#,
            px(xv),
            h - m + 16.0,
            m - 6.0,
            py(yv) + 4.0
        );
    }
    let _ = write!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">{xlabel}</text><text x="14" y="{}" transform="rotate(-90 14 {})" text-anchor="middle">{ylabel}</text>"#,
        w / 2.0,
        h - 16.0,
        h / 2.0,
        h / 2.0
    );
    for (i, (label, points)) in series.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let d: Vec<String> = points
            .iter()
            .map(|(x, y)| format!("{:.1},{:.1}", px(*x), py(*y)))
            .collect();
        let _ = write!(
            s,
            r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="2"/>"#,
            d.join(" ")
        );
        for (x, y) in points {
            let _ = write!(
                s,
                r#"<circle cx="{:.1}" cy="{:.1}" r="3" fill="{colour}"/>"#,
                px(*x),
                py(*y)
            );
        }
        let _ = write!(
            s,
            r#"<text x="{}" y="{}" fill="{colour}">{label}</text>"#,
            w - m - 120.0,
            m + 16.0 * i as f64
        );
    }
    s.push_str("</svg>\n");
    s
}
