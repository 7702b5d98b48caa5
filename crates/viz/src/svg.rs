//! The picture builder and its SVG writer.

use nalgebra::{Matrix2, Matrix3, Point2};
use std::fmt::Write as _;
use std::path::Path;
use tmpnav_world::{Rect, RegionKind, Scenario};

/// The x,y block of a 3×3 pose covariance (what an ellipse on the map can show).
pub fn xy_block(covariance: &Matrix3<f64>) -> Matrix2<f64> {
    covariance.fixed_view::<2, 2>(0, 0).into_owned()
}

/// Distinct, colour-blind-friendly route colours (Okabe–Ito), used in turn.
#[derive(Debug, Clone, Copy)]
pub struct Palette;

impl Palette {
    const COLOURS: [&'static str; 7] = [
        "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000",
    ];

    /// The `i`-th colour, cycling.
    pub fn colour(i: usize) -> &'static str {
        Self::COLOURS[i % Self::COLOURS.len()]
    }
}

/// Landmark star colours (the paper marks each landmark with its own coloured star).
const LANDMARK_COLOURS: [&str; 6] = [
    "#E41A1C", "#FF7F00", "#984EA3", "#A65628", "#F781BF", "#4DAF4A",
];

#[derive(Debug, Clone)]
enum LegendSymbol {
    Line {
        colour: String,
        width: f64,
        dashed: bool,
    },
    Dot {
        colour: String,
    },
    Ring {
        colour: String,
    },
    Cross {
        colour: String,
    },
    Star {
        colour: String,
    },
    Ellipse {
        colour: String,
    },
    Fill {
        colour: String,
    },
}

#[derive(Debug, Clone)]
struct LegendEntry {
    label: String,
    symbol: LegendSymbol,
}

/// A picture of a part of the plane in metres, built layer by layer and written as SVG.
#[derive(Debug, Clone)]
pub struct Picture {
    bounds: Rect,
    pixels_per_metre: f64,
    title: Option<String>,
    /// SVG fragments in world coordinates' pixel mapping, drawn in insertion order.
    body: Vec<String>,
    /// Drawn last so labels stay on top of routes and ellipses.
    labels: Vec<String>,
    legend: Vec<LegendEntry>,
    routes: usize,
}

const MARGIN_LEFT: f64 = 56.0;
const MARGIN_TOP: f64 = 36.0;
const MARGIN_BOTTOM: f64 = 48.0;
const LEGEND_MIN_WIDTH: f64 = 150.0;
/// Rough advance of one character at font size 12 (DejaVu Sans), for sizing the legend.
const LEGEND_CHAR_WIDTH: f64 = 7.0;

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl Picture {
    /// An empty picture of `bounds` at `pixels_per_metre` (20 suits an office floor).
    pub fn new(bounds: Rect, pixels_per_metre: f64) -> Picture {
        Picture {
            bounds,
            pixels_per_metre: if pixels_per_metre > 0.0 {
                pixels_per_metre
            } else {
                20.0
            },
            title: None,
            body: Vec::new(),
            labels: Vec::new(),
            legend: Vec::new(),
            routes: 0,
        }
    }

    /// A picture of the scenario's map: regions (tinted by kind, named), walls, landmarks
    /// (stars with labels). Sized so the longer side is about 800 px.
    pub fn of_scenario(scenario: &Scenario) -> Picture {
        let b = scenario.world.bounds();
        let ppm = (800.0 / b.width().max(b.height())).clamp(4.0, 60.0);
        let mut picture = Picture::new(b, ppm);
        picture.title = Some(scenario.name.clone());
        picture.add_scenario(scenario);
        picture
    }

    /// Sets the title printed above the map.
    pub fn set_title(&mut self, title: impl Into<String>) -> &mut Self {
        self.title = Some(title.into());
        self
    }

    fn px(&self, p: &Point2<f64>) -> (f64, f64) {
        (
            MARGIN_LEFT + (p.x - self.bounds.min.x) * self.pixels_per_metre,
            MARGIN_TOP + (self.bounds.max.y - p.y) * self.pixels_per_metre,
        )
    }

    fn map_size(&self) -> (f64, f64) {
        (
            self.bounds.width() * self.pixels_per_metre,
            self.bounds.height() * self.pixels_per_metre,
        )
    }

    fn polyline_d(&self, points: &[Point2<f64>]) -> String {
        let mut d = String::new();
        for (i, p) in points.iter().enumerate() {
            let (x, y) = self.px(p);
            let _ = write!(d, "{}{x:.1},{y:.1}", if i == 0 { "M" } else { " L" });
        }
        d
    }

    fn push_legend(&mut self, label: &str, symbol: LegendSymbol) {
        if !label.is_empty() && !self.legend.iter().any(|e| e.label == label) {
            self.legend.push(LegendEntry {
                label: label.to_string(),
                symbol,
            });
        }
    }

    /// Draws the scenario's regions, walls and landmarks.
    pub fn add_scenario(&mut self, scenario: &Scenario) -> &mut Self {
        let mut kinds_seen: Vec<RegionKind> = Vec::new();
        for region in &scenario.regions {
            let (fill, stroke) = region_colours(region.kind);
            let mut d = self.polyline_d(&region.polygon);
            d.push_str(" Z");
            self.body.push(format!(
                r#"<path d="{d}" fill="{fill}" stroke="{stroke}" stroke-width="1" stroke-dasharray="4 3"/>"#
            ));
            let (x, y) = self.px(&region.centroid());
            self.labels.push(format!(
                r#"<text x="{x:.1}" y="{:.1}" font-size="15" font-weight="bold" text-anchor="middle" fill="{stroke}" stroke="white" stroke-width="3.5" stroke-linejoin="round" paint-order="stroke">{}</text>"#,
                y + 5.0,
                escape(&region.name)
            ));
            if !kinds_seen.contains(&region.kind) {
                kinds_seen.push(region.kind);
            }
        }
        for kind in kinds_seen {
            let (fill, _) = region_colours(kind);
            self.push_legend(
                &format!("region: {}", kind.as_str()),
                LegendSymbol::Fill {
                    colour: fill.to_string(),
                },
            );
        }
        if let Some(grid) = scenario.world.occupancy() {
            // Obstacle cells as one path of unit squares per row run, in grey.
            let mut d = String::new();
            for row in 0..grid.height {
                let mut column = 0;
                while column < grid.width {
                    if grid.blocked[row * grid.width + column] {
                        let start = column;
                        while column < grid.width && grid.blocked[row * grid.width + column] {
                            column += 1;
                        }
                        let a = Point2::new(
                            grid.origin.x + start as f64 * grid.resolution,
                            grid.origin.y + (row + 1) as f64 * grid.resolution,
                        );
                        let (x, y) = self.px(&a);
                        let w = (column - start) as f64 * grid.resolution * self.pixels_per_metre;
                        let h = grid.resolution * self.pixels_per_metre;
                        let _ = write!(d, "M{x:.1},{y:.1} h{w:.1} v{h:.1} h{:.1} Z ", -w);
                    } else {
                        column += 1;
                    }
                }
            }
            self.body
                .push(format!(r##"<path d="{d}" fill="#9a9a9a" stroke="none"/>"##));
            self.push_legend(
                "obstacle cells",
                LegendSymbol::Fill {
                    colour: "#9a9a9a".into(),
                },
            );
        }
        let mut solid = String::new();
        for polygon in scenario.world.obstacles() {
            solid.push_str(&self.polyline_d(polygon));
            solid.push_str(" Z ");
        }
        if !solid.is_empty() {
            self.body.push(format!(
                r##"<path d="{solid}" fill="#9a9a9a" stroke="none"/>"##
            ));
            self.push_legend(
                "obstacle",
                LegendSymbol::Fill {
                    colour: "#9a9a9a".into(),
                },
            );
        }
        let mut d = String::new();
        for [a, b] in scenario.world.walls() {
            let (x1, y1) = self.px(a);
            let (x2, y2) = self.px(b);
            let _ = write!(d, "M{x1:.1},{y1:.1} L{x2:.1},{y2:.1} ");
        }
        let wall_width = (0.15 * self.pixels_per_metre).clamp(1.5, 4.0);
        self.body.push(format!(
            r##"<path d="{d}" fill="none" stroke="#222" stroke-width="{wall_width:.1}" stroke-linecap="square"/>"##
        ));
        self.push_legend(
            "wall",
            LegendSymbol::Line {
                colour: "#222".into(),
                width: wall_width,
                dashed: false,
            },
        );
        for (i, landmark) in scenario.landmarks.iter().enumerate() {
            let colour = LANDMARK_COLOURS[i % LANDMARK_COLOURS.len()];
            let (x, y) = self.px(&landmark.position);
            self.labels.push(star(x, y, 8.0, colour));
            // Dark text on a white halo reads on every background (free space, regions,
            // obstacle cells, routes); the star carries the landmark's colour, and a
            // light colour (pink, orange) as text on a light region did not read.
            self.labels.push(format!(
                r##"<text x="{:.1}" y="{:.1}" font-size="12" font-weight="bold" fill="#1a1a1a" stroke="white" stroke-width="3.5" stroke-linejoin="round" paint-order="stroke">{}</text>"##,
                x + 9.0,
                y - 6.0,
                escape(&landmark.label)
            ));
        }
        if !scenario.landmarks.is_empty() {
            self.push_legend(
                "landmark",
                LegendSymbol::Star {
                    colour: LANDMARK_COLOURS[0].into(),
                },
            );
        }
        let (x, y) = self.px(&Point2::new(scenario.start.mean.x, scenario.start.mean.y));
        let theta = scenario.start.mean.z;
        let (dx, dy) = (14.0 * theta.cos(), -14.0 * theta.sin());
        self.labels.push(format!(
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="4" fill="#111"/><line x1="{x:.1}" y1="{y:.1}" x2="{:.1}" y2="{:.1}" stroke="#111" stroke-width="2"/>"##,
            x + dx,
            y + dy
        ));
        self.push_legend(
            "start pose",
            LegendSymbol::Dot {
                colour: "#111".into(),
            },
        );
        self
    }

    /// Draws a roadmap: `nodes` as small dots and `edges` as index pairs into `nodes`
    /// (pairs out of range are skipped).
    pub fn add_roadmap(&mut self, nodes: &[Point2<f64>], edges: &[(usize, usize)]) -> &mut Self {
        let mut d = String::new();
        for &(a, b) in edges {
            if let (Some(a), Some(b)) = (nodes.get(a), nodes.get(b)) {
                let (x1, y1) = self.px(a);
                let (x2, y2) = self.px(b);
                let _ = write!(d, "M{x1:.1},{y1:.1} L{x2:.1},{y2:.1} ");
            }
        }
        self.body.push(format!(
            r##"<path d="{d}" fill="none" stroke="#b8c4d6" stroke-width="0.6"/>"##
        ));
        let mut dots = String::new();
        for p in nodes {
            let (x, y) = self.px(p);
            let _ = write!(
                dots,
                "M{:.1},{y:.1} a1.6,1.6 0 1,0 3.2,0 a1.6,1.6 0 1,0 -3.2,0 ",
                x - 1.6
            );
        }
        self.body
            .push(format!(r##"<path d="{dots}" fill="#4a5a70"/>"##));
        self.push_legend(
            &format!("roadmap ({} nodes, {} edges)", nodes.len(), edges.len()),
            LegendSymbol::Dot {
                colour: "#4a5a70".into(),
            },
        );
        self
    }

    /// Draws marked points (e.g. region instantiations) as hollow circles.
    pub fn add_points(&mut self, label: &str, points: &[Point2<f64>], colour: &str) -> &mut Self {
        let mut body = String::new();
        for p in points {
            let (x, y) = self.px(p);
            let _ = write!(
                body,
                r#"<circle cx="{x:.1}" cy="{y:.1}" r="3.5" fill="none" stroke="{colour}" stroke-width="1.5"/>"#
            );
        }
        self.body.push(body);
        self.push_legend(
            label,
            LegendSymbol::Ring {
                colour: colour.to_string(),
            },
        );
        self
    }

    /// Draws a route (a polyline of positions) in the next palette colour and returns the
    /// colour used.
    pub fn add_route(&mut self, label: &str, positions: &[Point2<f64>]) -> String {
        let colour = self.next_colour();
        self.draw_route(label, positions, &colour);
        colour
    }

    fn draw_route(&mut self, label: &str, positions: &[Point2<f64>], colour: &str) {
        if positions.len() >= 2 {
            let d = self.polyline_d(positions);
            self.body.push(format!(
                r#"<path d="{d}" fill="none" stroke="{colour}" stroke-width="2.5" stroke-linejoin="round" stroke-linecap="round"/>"#
            ));
        }
        for p in positions {
            let (x, y) = self.px(p);
            self.body.push(format!(
                r#"<circle cx="{x:.1}" cy="{y:.1}" r="2.4" fill="{colour}"/>"#
            ));
        }
        self.push_legend(
            label,
            LegendSymbol::Line {
                colour: colour.to_string(),
                width: 2.5,
                dashed: false,
            },
        );
    }

    /// Draws a motion plan: its route, and at each node the 2σ ellipse of the x,y block of
    /// the covariance (`covariances[i]` belongs to `positions[i]`; extra entries on either
    /// side are ignored). Returns the colour used.
    pub fn add_plan(
        &mut self,
        label: &str,
        positions: &[Point2<f64>],
        covariances: &[Matrix2<f64>],
    ) -> String {
        let colour = self.next_colour();
        for (p, c) in positions.iter().zip(covariances) {
            if let Some(e) = self.ellipse(p, c, &colour) {
                self.body.push(e);
            }
        }
        self.draw_route(label, positions, &colour);
        self.push_legend(
            "2σ position ellipse",
            LegendSymbol::Ellipse {
                colour: "#555".into(),
            },
        );
        colour
    }

    fn ellipse(&self, p: &Point2<f64>, c: &Matrix2<f64>, colour: &str) -> Option<String> {
        let sym = (c + c.transpose()) * 0.5;
        if !sym.iter().all(|v| v.is_finite()) {
            return None;
        }
        let eig = sym.symmetric_eigen();
        let (i_major, i_minor) = if eig.eigenvalues[0] >= eig.eigenvalues[1] {
            (0, 1)
        } else {
            (1, 0)
        };
        let major = 2.0 * eig.eigenvalues[i_major].max(0.0).sqrt() * self.pixels_per_metre;
        let minor = 2.0 * eig.eigenvalues[i_minor].max(0.0).sqrt() * self.pixels_per_metre;
        let v = eig.eigenvectors.column(i_major);
        // Screen y points down, so the world angle is negated.
        let angle = -v[1].atan2(v[0]).to_degrees();
        let (x, y) = self.px(p);
        Some(format!(
            r#"<ellipse cx="{x:.1}" cy="{y:.1}" rx="{:.2}" ry="{:.2}" transform="rotate({angle:.1} {x:.1} {y:.1})" fill="{colour}" fill-opacity="0.15" stroke="{colour}" stroke-width="1"/>"#,
            major.max(0.5),
            minor.max(0.5)
        ))
    }

    /// Draws Monte Carlo traces (true robot positions of simulated runs) as thin polylines.
    pub fn add_traces(&mut self, label: &str, traces: &[Vec<Point2<f64>>]) -> String {
        let colour = self.next_colour();
        let mut body = String::new();
        for trace in traces.iter().filter(|t| t.len() >= 2) {
            let d = self.polyline_d(trace);
            let _ = write!(
                body,
                r#"<path d="{d}" fill="none" stroke="{colour}" stroke-width="0.9" stroke-opacity="0.55"/>"#
            );
        }
        self.body.push(body);
        self.push_legend(
            &format!("{label} ({} runs)", traces.len()),
            LegendSymbol::Line {
                colour: colour.clone(),
                width: 0.9,
                dashed: false,
            },
        );
        colour
    }

    /// The next palette colour (what the next route, plan or trace set would get); for
    /// callers that draw several pieces of one thing in one colour.
    pub fn next_colour(&mut self) -> String {
        let colour = Palette::colour(self.routes).to_string();
        self.routes += 1;
        colour
    }

    /// Draws one 2σ ellipse of a 2×2 position covariance (the semi-axes are twice the
    /// standard deviations along the eigenvectors: about 86% of a 2-D Gaussian's mass).
    pub fn add_ellipse(
        &mut self,
        centre: &Point2<f64>,
        covariance_xy: &Matrix2<f64>,
        colour: &str,
    ) -> &mut Self {
        if let Some(e) = self.ellipse(centre, covariance_xy, colour) {
            self.body.push(e);
        }
        self
    }

    /// Draws one polyline in `colour` with `opacity` (0–1) and no legend entry; add one with
    /// [`Picture::add_legend_line`].
    pub fn add_trace(&mut self, points: &[Point2<f64>], colour: &str, opacity: f64) -> &mut Self {
        if points.len() >= 2 {
            let d = self.polyline_d(points);
            self.body.push(format!(
                r#"<path d="{d}" fill="none" stroke="{colour}" stroke-width="0.9" stroke-opacity="{:.2}"/>"#,
                opacity.clamp(0.0, 1.0)
            ));
        }
        self
    }

    /// Marks a point with a cross (e.g. where a simulated run collided) and lists `label`
    /// once in the legend.
    pub fn add_marker(&mut self, label: &str, point: &Point2<f64>, colour: &str) -> &mut Self {
        let (x, y) = self.px(point);
        self.labels.push(cross(x, y, colour));
        self.push_legend(
            label,
            LegendSymbol::Cross {
                colour: colour.to_string(),
            },
        );
        self
    }

    /// Adds a legend entry drawn as a line in `colour`.
    pub fn add_legend_line(&mut self, label: &str, colour: &str) -> &mut Self {
        self.push_legend(
            label,
            LegendSymbol::Line {
                colour: colour.to_string(),
                width: 2.5,
                dashed: false,
            },
        );
        self
    }

    fn axes(&self) -> String {
        let (w, h) = self.map_size();
        let mut s = String::new();
        let _ = write!(
            s,
            r##"<rect x="{MARGIN_LEFT}" y="{MARGIN_TOP}" width="{w:.1}" height="{h:.1}" fill="none" stroke="#888" stroke-width="1"/>"##
        );
        let span = self.bounds.width().max(self.bounds.height());
        let step = [1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0]
            .into_iter()
            .find(|s| span / s <= 12.0)
            .unwrap_or(1000.0);
        let bottom = MARGIN_TOP + h;
        let mut x = (self.bounds.min.x / step).ceil() * step;
        while x <= self.bounds.max.x + 1e-9 {
            let (px, _) = self.px(&Point2::new(x, self.bounds.min.y));
            let _ = write!(
                s,
                r##"<line x1="{px:.1}" y1="{bottom:.1}" x2="{px:.1}" y2="{:.1}" stroke="#555"/><text x="{px:.1}" y="{:.1}" font-size="11" text-anchor="middle" fill="#333">{}</text>"##,
                bottom + 5.0,
                bottom + 18.0,
                format_tick(x)
            );
            x += step;
        }
        let mut y = (self.bounds.min.y / step).ceil() * step;
        while y <= self.bounds.max.y + 1e-9 {
            let (_, py) = self.px(&Point2::new(self.bounds.min.x, y));
            let _ = write!(
                s,
                r##"<line x1="{:.1}" y1="{py:.1}" x2="{MARGIN_LEFT}" y2="{py:.1}" stroke="#555"/><text x="{:.1}" y="{:.1}" font-size="11" text-anchor="end" fill="#333">{}</text>"##,
                MARGIN_LEFT - 5.0,
                MARGIN_LEFT - 8.0,
                py + 4.0,
                format_tick(y)
            );
            y += step;
        }
        let _ = write!(
            s,
            r##"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle" fill="#333">x (m)</text>"##,
            MARGIN_LEFT + w / 2.0,
            bottom + 36.0
        );
        let (cx, cy) = (16.0, MARGIN_TOP + h / 2.0);
        let _ = write!(
            s,
            r##"<text x="{cx:.1}" y="{cy:.1}" font-size="12" text-anchor="middle" fill="#333" transform="rotate(-90 {cx:.1} {cy:.1})">y (m)</text>"##
        );
        s
    }

    fn legend_width(&self) -> f64 {
        let longest = self
            .legend
            .iter()
            .map(|e| e.label.chars().count())
            .max()
            .unwrap_or(0);
        (longest as f64 * LEGEND_CHAR_WIDTH + 70.0).max(LEGEND_MIN_WIDTH)
    }

    fn legend_svg(&self) -> String {
        let (w, _) = self.map_size();
        let x0 = MARGIN_LEFT + w + 16.0;
        let mut s = String::new();
        let height = 14.0 + 20.0 * self.legend.len() as f64;
        let _ = write!(
            s,
            r##"<rect x="{x0:.1}" y="{MARGIN_TOP}" width="{:.1}" height="{height:.1}" fill="white" stroke="#aaa" rx="4"/>"##,
            self.legend_width() - 24.0
        );
        for (i, entry) in self.legend.iter().enumerate() {
            let y = MARGIN_TOP + 17.0 + 20.0 * i as f64;
            let sx = x0 + 10.0;
            let symbol = match &entry.symbol {
                LegendSymbol::Line {
                    colour,
                    width,
                    dashed,
                } => format!(
                    r#"<line x1="{sx:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="{colour}" stroke-width="{width:.1}"{}/>"#,
                    sx + 22.0,
                    if *dashed {
                        r#" stroke-dasharray="4 3""#
                    } else {
                        ""
                    }
                ),
                LegendSymbol::Dot { colour } => format!(
                    r#"<circle cx="{:.1}" cy="{y:.1}" r="3.5" fill="{colour}"/>"#,
                    sx + 11.0
                ),
                LegendSymbol::Ring { colour } => format!(
                    r#"<circle cx="{:.1}" cy="{y:.1}" r="3.5" fill="none" stroke="{colour}" stroke-width="1.5"/>"#,
                    sx + 11.0
                ),
                LegendSymbol::Cross { colour } => cross(sx + 11.0, y, colour),
                LegendSymbol::Star { colour } => star(sx + 11.0, y, 7.0, colour),
                LegendSymbol::Ellipse { colour } => format!(
                    r#"<ellipse cx="{:.1}" cy="{y:.1}" rx="10" ry="5" fill="{colour}" fill-opacity="0.15" stroke="{colour}"/>"#,
                    sx + 11.0
                ),
                LegendSymbol::Fill { colour } => format!(
                    r##"<rect x="{sx:.1}" y="{:.1}" width="22" height="12" fill="{colour}" stroke="#777"/>"##,
                    y - 6.0
                ),
            };
            s.push_str(&symbol);
            let _ = write!(
                s,
                r##"<text x="{:.1}" y="{:.1}" font-size="12" fill="#222">{}</text>"##,
                sx + 30.0,
                y + 4.0,
                escape(&entry.label)
            );
        }
        s
    }

    /// The picture as an SVG document.
    pub fn to_svg(&self) -> String {
        let (w, h) = self.map_size();
        let width = MARGIN_LEFT + w + self.legend_width();
        let height = (MARGIN_TOP + h + MARGIN_BOTTOM)
            .max(MARGIN_TOP + 34.0 + 20.0 * self.legend.len() as f64);
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.1} {height:.1}" font-family="DejaVu Sans, Helvetica, Arial, sans-serif">"#
        );
        let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
        if let Some(title) = &self.title {
            let _ = writeln!(
                s,
                r##"<text x="{MARGIN_LEFT}" y="{:.1}" font-size="16" font-weight="bold" fill="#222">{}</text>"##,
                MARGIN_TOP - 12.0,
                escape(title)
            );
        }
        // Clip map content to the map rectangle so stray ellipses do not cover the axes.
        let _ = writeln!(
            s,
            r#"<defs><clipPath id="map"><rect x="{MARGIN_LEFT}" y="{MARGIN_TOP}" width="{w:.1}" height="{h:.1}"/></clipPath></defs>"#
        );
        let _ = writeln!(s, r#"<g clip-path="url(#map)">"#);
        for fragment in self.body.iter().chain(&self.labels) {
            s.push_str(fragment);
            s.push('\n');
        }
        s.push_str("</g>\n");
        s.push_str(&self.axes());
        s.push('\n');
        s.push_str(&self.legend_svg());
        s.push_str("\n</svg>\n");
        s
    }

    /// Writes the SVG to `path`.
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        std::fs::write(path, self.to_svg())
    }
}

fn format_tick(v: f64) -> String {
    if v.fract() == 0.0 {
        format!("{v:.0}")
    } else {
        format!("{v}")
    }
}

fn region_colours(kind: RegionKind) -> (&'static str, &'static str) {
    match kind {
        RegionKind::Start => ("#d9f2d9", "#2e7d32"),
        RegionKind::Cubicle => ("#dde8f7", "#1f4e8c"),
        RegionKind::Lift => ("#f3e0f5", "#7b1fa2"),
        RegionKind::Object => ("#fff1c2", "#8a6100"),
        RegionKind::Goal => ("#fadbd8", "#b71c1c"),
    }
}

fn cross(cx: f64, cy: f64, colour: &str) -> String {
    format!(
        r#"<path d="M{:.1},{:.1} L{:.1},{:.1} M{:.1},{:.1} L{:.1},{:.1}" stroke="{colour}" stroke-width="2.2"/>"#,
        cx - 5.0,
        cy - 5.0,
        cx + 5.0,
        cy + 5.0,
        cx - 5.0,
        cy + 5.0,
        cx + 5.0,
        cy - 5.0
    )
}

fn star(cx: f64, cy: f64, r: f64, colour: &str) -> String {
    let mut points = String::new();
    for k in 0..10 {
        let radius = if k % 2 == 0 { r } else { r * 0.45 };
        let a = std::f64::consts::PI / 5.0 * k as f64 - std::f64::consts::FRAC_PI_2;
        let _ = write!(
            points,
            "{:.1},{:.1} ",
            cx + radius * a.cos(),
            cy + radius * a.sin()
        );
    }
    format!(r##"<polygon points="{points}" fill="{colour}" stroke="#222" stroke-width="0.8"/>"##)
}
