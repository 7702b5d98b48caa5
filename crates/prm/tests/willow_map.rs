//! The Willow Garage scenario is traced from a real scan (`scenarios/maps/willow-full-0.05.pgm`,
//! with laser speckle and unknown cells). Oracle: the PGM read here byte by byte, sharing no
//! code with `tmpnav-world`'s map reader or its collision checks. Every roadmap node, and every
//! point of every edge at 1 cm spacing, must keep the robot disc on pixels the scan saw as
//! free (map_server's trinary rule: occupancy `1 - p/255` below `free_thresh` = 0.196, i.e.
//! values 206–255; the scan's free cells are 254): never on an unknown (205) or an
//! occupied cell.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::Point2;
use std::path::{Path, PathBuf};
use tmpnav_prm::{Roadmap, scenario as prm_scenario};
use tmpnav_world::Scenario;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A binary (P5) 8-bit PGM: width, height and the pixels, first row at the top.
struct Pgm {
    width: usize,
    height: usize,
    pixels: Vec<u8>,
}

fn read_pgm(path: &Path) -> Pgm {
    let bytes = std::fs::read(path).expect("the Willow PGM is part of the repository");
    let mut fields = Vec::new();
    let mut at = 0;
    while fields.len() < 4 {
        if bytes[at] == b'#' {
            while bytes[at] != b'\n' {
                at += 1;
            }
        } else if bytes[at].is_ascii_whitespace() {
            at += 1;
        } else {
            let start = at;
            while !bytes[at].is_ascii_whitespace() {
                at += 1;
            }
            fields.push(String::from_utf8_lossy(&bytes[start..at]).into_owned());
        }
    }
    assert_eq!(fields[0], "P5");
    assert_eq!(fields[3], "255");
    let (width, height) = (fields[1].parse().unwrap(), fields[2].parse().unwrap());
    let pixels = bytes[at + 1..].to_vec();
    assert_eq!(pixels.len(), width * height);
    Pgm {
        width,
        height,
        pixels,
    }
}

/// map_server's trinary rule with the YAML's `free_thresh` (no `negate`).
fn is_free(value: u8) -> bool {
    1.0 - f64::from(value) / 255.0 < 0.196
}

/// Resolution and origin of the map_server YAML (0.05 m, origin at 0, 0).
const RESOLUTION: f64 = 0.05;

impl Pgm {
    /// The pixel under world point (x, y), `None` outside the image.
    fn pixel(&self, column: i64, row_from_bottom: i64) -> Option<u8> {
        if column < 0
            || row_from_bottom < 0
            || column >= self.width as i64
            || row_from_bottom >= self.height as i64
        {
            return None;
        }
        let row = self.height - 1 - row_from_bottom as usize;
        Some(self.pixels[row * self.width + column as usize])
    }

    /// The first pixel value other than free under a disc, with its cell.
    fn disc_blocker(&self, p: Point2<f64>, radius: f64) -> Option<(i64, i64, Option<u8>)> {
        let lo_c = ((p.x - radius) / RESOLUTION).floor() as i64;
        let hi_c = ((p.x + radius) / RESOLUTION).floor() as i64;
        let lo_r = ((p.y - radius) / RESOLUTION).floor() as i64;
        let hi_r = ((p.y + radius) / RESOLUTION).floor() as i64;
        for c in lo_c..=hi_c {
            for r in lo_r..=hi_r {
                // Distance from the disc centre to the cell's square.
                let (x0, y0) = (c as f64 * RESOLUTION, r as f64 * RESOLUTION);
                let dx = (x0 - p.x).max(0.0).max(p.x - (x0 + RESOLUTION));
                let dy = (y0 - p.y).max(0.0).max(p.y - (y0 + RESOLUTION));
                if dx.hypot(dy) >= radius {
                    continue;
                }
                let value = self.pixel(c, r);
                if !value.is_some_and(is_free) {
                    return Some((c, r, value));
                }
            }
        }
        None
    }
}

#[test]
fn the_willow_roadmap_stays_on_cells_the_scan_saw_free() {
    let scenario = Scenario::load(&root().join("scenarios/willow.json")).unwrap();
    let pgm = read_pgm(&root().join("scenarios/maps/willow-full-0.05.pgm"));
    assert_eq!((pgm.width, pgm.height), (1165, 945));
    assert!(!is_free(205) && is_free(206) && is_free(254));
    let unknown = pgm.pixels.iter().filter(|&&v| v == 205).count();
    assert!(
        unknown > pgm.pixels.len() / 3,
        "the map has unknown cells to avoid"
    );

    let config = prm_scenario::roadmap_config(&scenario);
    let roadmap =
        Roadmap::build(&scenario, &config, prm_scenario::start_position(&scenario)).unwrap();
    assert!(roadmap.nodes.len() > 1000, "{} nodes", roadmap.nodes.len());
    // The bare robot radius: the planner keeps `clearance` more, execution needs this much.
    let radius = scenario.robot.radius;
    for (id, node) in roadmap.nodes.iter().enumerate() {
        assert_eq!(
            pgm.disc_blocker(node.position, radius),
            None,
            "node {id} at {:?} touches a cell that is not free",
            node.position
        );
    }
    let mut checked = 0usize;
    for edge in roadmap.edges.iter().filter(|e| e.from < e.to) {
        let (a, b) = (
            roadmap.nodes[edge.from].position,
            roadmap.nodes[edge.to].position,
        );
        let steps = ((b - a).norm() / 0.01).ceil().max(1.0) as usize;
        for i in 0..=steps {
            let p = a + (b - a) * (i as f64 / steps as f64);
            if let Some(blocker) = pgm.disc_blocker(p, radius) {
                panic!(
                    "edge {} -> {} passes {p:?} over cell (column, row from bottom, value) {blocker:?}",
                    edge.from, edge.to
                );
            }
            checked += 1;
        }
    }
    assert!(checked > 100_000, "{checked} points checked");
}
