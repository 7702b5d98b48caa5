//! The SVG carries what was asked for, at the right place and size.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::{Matrix2, Matrix3, Point2};
use std::path::PathBuf;
use tmpnav_viz::{Palette, Picture, xy_block};
use tmpnav_world::{Rect, Scenario};

fn bounds() -> Rect {
    Rect {
        min: Point2::new(0.0, 0.0),
        max: Point2::new(10.0, 5.0),
    }
}

/// The attribute `name` of every `<tag …>` element, as numbers.
fn attributes(svg: &str, tag: &str, name: &str) -> Vec<f64> {
    svg.split(&format!("<{tag} "))
        .skip(1)
        .filter_map(|rest| {
            let element = format!(" {}", &rest[..rest.find('>')?]);
            let start = element.find(&format!(" {name}=\""))? + name.len() + 3;
            element[start..].split('"').next()?.parse().ok()
        })
        .collect()
}

#[test]
fn ellipses_have_two_sigma_axes_and_the_right_rotation() {
    let mut picture = Picture::new(bounds(), 10.0);
    let at = [Point2::new(5.0, 2.5), Point2::new(2.0, 1.0)];
    // σx = 1, σy = 0.5 → 2σ semi-axes of 20 and 10 px at 10 px/m.
    let axis_aligned = Matrix2::new(1.0, 0.0, 0.0, 0.25);
    // Eigenvalues 1.5 and 0.5 along the diagonals: major axis at +45° in the world.
    let rotated = Matrix2::new(1.0, 0.5, 0.5, 1.0);
    picture.add_plan("plan", &at, &[axis_aligned, rotated]);
    let svg = picture.to_svg();
    let rx = attributes(&svg, "ellipse", "rx");
    let ry = attributes(&svg, "ellipse", "ry");
    // The legend adds one ellipse symbol (rx = 10, ry = 5) at the end.
    assert_eq!(rx.len(), 3);
    assert!((rx[0] - 20.0).abs() < 0.01 && (ry[0] - 10.0).abs() < 0.01);
    assert!((rx[1] - 2.0 * 1.5f64.sqrt() * 10.0).abs() < 0.01);
    assert!((ry[1] - 2.0 * 0.5f64.sqrt() * 10.0).abs() < 0.01);
    // World +45° is screen −45° (the y axis points down on screen).
    assert!(svg.contains("rotate(-45.0 "), "{svg}");
    // Centre of the first ellipse: x = 56 + 5·10, y = 36 + (5 − 2.5)·10.
    let cx = attributes(&svg, "ellipse", "cx");
    let cy = attributes(&svg, "ellipse", "cy");
    assert_eq!((cx[0], cy[0]), (106.0, 61.0));
}

#[test]
fn xy_block_takes_the_position_part() {
    let c = Matrix3::new(1.0, 2.0, 3.0, 2.0, 5.0, 6.0, 3.0, 6.0, 9.0);
    assert_eq!(xy_block(&c), Matrix2::new(1.0, 2.0, 2.0, 5.0));
}

#[test]
fn routes_get_distinct_colours_and_legend_entries() {
    let mut picture = Picture::new(bounds(), 10.0);
    let a = picture.add_route("config 1", &[Point2::new(1.0, 1.0), Point2::new(9.0, 1.0)]);
    let b = picture.add_route("config 4", &[Point2::new(1.0, 1.0), Point2::new(9.0, 4.0)]);
    assert_ne!(a, b);
    assert_eq!(a, Palette::colour(0));
    let traces = vec![
        vec![Point2::new(1.0, 1.0), Point2::new(2.0, 2.0)],
        vec![Point2::new(1.0, 1.2), Point2::new(2.0, 2.1)],
    ];
    let c = picture.add_traces("Monte Carlo", &traces);
    assert_ne!(c, b);
    let svg = picture.to_svg();
    assert!(svg.contains(">config 1</text>") && svg.contains(">config 4</text>"));
    assert!(svg.contains(">Monte Carlo (2 runs)</text>"));
    assert!(svg.contains(">x (m)</text>") && svg.contains(">y (m)</text>"));
    // Ticks every 1 m on a 10 m span: labels 0 … 10 on x.
    for t in 0..=10 {
        assert!(svg.contains(&format!(">{t}</text>")), "tick {t}");
    }
}

#[test]
fn roadmap_skips_bad_indices_and_counts_in_the_legend() {
    let mut picture = Picture::new(bounds(), 10.0);
    let nodes = [
        Point2::new(1.0, 1.0),
        Point2::new(2.0, 1.0),
        Point2::new(2.0, 2.0),
    ];
    picture.add_roadmap(&nodes, &[(0, 1), (1, 2), (2, 7)]);
    let svg = picture.to_svg();
    assert!(svg.contains("roadmap (3 nodes, 3 edges)"));
    // Two drawable edges: two move-to commands in the edge path (plus none for the bad one).
    let edge_path = svg
        .lines()
        .find(|l| l.contains("stroke=\"#b8c4d6\""))
        .unwrap();
    assert_eq!(edge_path.matches('M').count(), 2);
}

#[test]
fn scenario_picture_names_regions_and_landmarks() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/office.json");
    let scenario = Scenario::load(&path).unwrap();
    let svg = Picture::of_scenario(&scenario).to_svg();
    for region in &scenario.regions {
        assert!(
            svg.contains(&format!(">{}</text>", region.name)),
            "{}",
            region.name
        );
    }
    for landmark in &scenario.landmarks {
        assert!(svg.contains(&format!(">{}</text>", landmark.label)));
    }
    assert!(svg.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\""));
    assert!(svg.trim_end().ends_with("</svg>"));
    // Labels with markup characters are escaped.
    let mut picture = Picture::new(bounds(), 10.0);
    picture.add_route("a < b & c", &[Point2::new(1.0, 1.0), Point2::new(2.0, 2.0)]);
    assert!(picture.to_svg().contains(">a &lt; b &amp; c</text>"));
}

#[test]
fn single_pieces_for_callers_that_style_their_own_runs() {
    let mut picture = Picture::new(bounds(), 10.0);
    let colour = picture.next_colour();
    assert_eq!(colour, Palette::colour(0));
    picture
        .add_trace(
            &[Point2::new(1.0, 1.0), Point2::new(3.0, 2.0)],
            &colour,
            0.4,
        )
        .add_legend_line("runs that arrived", &colour)
        .add_marker("collision", &Point2::new(3.0, 2.0), "#d00")
        .add_ellipse(
            &Point2::new(5.0, 2.5),
            &Matrix2::new(0.04, 0.0, 0.0, 0.01),
            &colour,
        );
    let svg = picture.to_svg();
    assert!(svg.contains(r#"stroke-opacity="0.40""#));
    assert!(svg.contains(">runs that arrived</text>") && svg.contains(">collision</text>"));
    // 2σ of σx = 0.2 m at 10 px/m is 4 px.
    let rx = attributes(&svg, "ellipse", "rx");
    assert!((rx[0] - 4.0).abs() < 1e-9, "{rx:?}");
    assert_eq!(picture.next_colour(), Palette::colour(1));
}
