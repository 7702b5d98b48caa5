//! Occupancy maps in ROS `map_server` format (a YAML file naming a PGM image) and their
//! tracing into wall segments.
//!
//! Cell semantics follow map_server's `trinary` mode: with `p` the pixel value scaled to
//! [0, 1], occupancy is `1 - p` (or `p` when `negate` is set); a cell is occupied above
//! `occupied_thresh`, free below `free_thresh`, unknown in between. Unknown cells are treated
//! as obstacles (nothing is known to be free there), and so is everything outside the image.

use crate::defaults;
use crate::error::ScenarioError;
use crate::geometry::{Point, Rect};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The YAML side of a map_server map.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapYaml {
    /// Image file, relative to the YAML file.
    pub image: String,
    /// Metres per pixel.
    pub resolution: f64,
    /// Pose `[x, y, yaw]` of the lower-left pixel's lower-left corner.
    pub origin: [f64; 3],
    /// Invert the image (0 or 1, as map_server writes it).
    #[serde(default)]
    pub negate: u8,
    /// Occupancy above which a cell is occupied.
    #[serde(default = "occupied_thresh")]
    pub occupied_thresh: f64,
    /// Occupancy below which a cell is free.
    #[serde(default = "free_thresh")]
    pub free_thresh: f64,
    /// Interpretation mode; only `trinary` is supported.
    #[serde(default)]
    pub mode: Option<String>,
}

fn occupied_thresh() -> f64 {
    defaults::MAP_OCCUPIED_THRESH
}

fn free_thresh() -> f64 {
    defaults::MAP_FREE_THRESH
}

/// A grayscale image as read from a PGM file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Pgm {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Largest pixel value.
    pub max_value: u16,
    /// Pixels, row-major, first row at the top of the image.
    pub pixels: Vec<u16>,
}

/// A grid of obstacle cells in world coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyGrid {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Side of one cell (m).
    pub resolution: f64,
    /// World position of the lower-left corner of cell (0, 0).
    pub origin: Point,
    /// Obstacle flags, row-major with row 0 at the *bottom* (world y grows with the row).
    pub blocked: Vec<bool>,
}

impl OccupancyGrid {
    /// The world rectangle the grid covers.
    pub fn extent(&self) -> Rect {
        Rect {
            min: self.origin,
            max: Point::new(
                self.origin.x + self.width as f64 * self.resolution,
                self.origin.y + self.height as f64 * self.resolution,
            ),
        }
    }

    /// Whether cell (column, row-from-bottom) is an obstacle; outside the grid counts as one.
    pub fn cell_blocked(&self, column: i64, row: i64) -> bool {
        if column < 0 || row < 0 || column >= self.width as i64 || row >= self.height as i64 {
            return true;
        }
        self.blocked[row as usize * self.width + column as usize]
    }

    /// Whether the world point lies in an obstacle cell (cell edges belong to the obstacle,
    /// so a point on the boundary between a free and a blocked cell is blocked).
    pub fn point_blocked(&self, p: &Point) -> bool {
        let u = (p.x - self.origin.x) / self.resolution;
        let v = (p.y - self.origin.y) / self.resolution;
        let (c, r) = (u.floor() as i64, v.floor() as i64);
        let mut blocked = self.cell_blocked(c, r);
        if u == u.floor() {
            blocked |= self.cell_blocked(c - 1, r);
        }
        if v == v.floor() {
            blocked |= self.cell_blocked(c, r - 1);
        }
        if u == u.floor() && v == v.floor() {
            blocked |= self.cell_blocked(c - 1, r - 1);
        }
        blocked
    }

    /// Builds a grid from an image and the YAML's parameters.
    pub fn from_image(
        image: &Pgm,
        yaml: &MapYaml,
        yaml_path: &Path,
    ) -> Result<Self, ScenarioError> {
        let bad = |message: String| ScenarioError::Map {
            path: yaml_path.to_path_buf(),
            message,
        };
        if !(yaml.resolution.is_finite() && yaml.resolution > 0.0) {
            return Err(bad(format!(
                "resolution: must be a positive number (got {})",
                yaml.resolution
            )));
        }
        if yaml.origin.iter().any(|v| !v.is_finite()) {
            return Err(bad("origin: must be finite".into()));
        }
        if yaml.origin[2] != 0.0 {
            return Err(bad(
                "not supported: a rotated map origin (yaw must be 0)".into()
            ));
        }
        if yaml.negate > 1 {
            return Err(bad(format!("negate: must be 0 or 1 (got {})", yaml.negate)));
        }
        for (name, value) in [
            ("occupied_thresh", yaml.occupied_thresh),
            ("free_thresh", yaml.free_thresh),
        ] {
            if !(0.0..=1.0).contains(&value) {
                return Err(bad(format!("{name}: must be in [0, 1] (got {value})")));
            }
        }
        if yaml.free_thresh > yaml.occupied_thresh {
            return Err(bad("free_thresh: must not exceed occupied_thresh".into()));
        }
        let mode = yaml.mode.as_deref().unwrap_or(defaults::MAP_MODE);
        if mode != "trinary" {
            return Err(bad(format!(
                "not supported: map mode `{mode}` (only trinary)"
            )));
        }
        let mut blocked = vec![false; image.width * image.height];
        for row_from_top in 0..image.height {
            let row = image.height - 1 - row_from_top;
            for column in 0..image.width {
                let pixel = image.pixels[row_from_top * image.width + column];
                let p = f64::from(pixel) / f64::from(image.max_value);
                let occupancy = if yaml.negate == 1 { p } else { 1.0 - p };
                let free = occupancy < yaml.free_thresh;
                blocked[row * image.width + column] = !free;
            }
        }
        Ok(OccupancyGrid {
            width: image.width,
            height: image.height,
            resolution: yaml.resolution,
            origin: Point::new(yaml.origin[0], yaml.origin[1]),
            blocked,
        })
    }

    /// Reads a map_server YAML file and its image.
    pub fn load(yaml_path: &Path) -> Result<Self, ScenarioError> {
        let text = read_to_string(yaml_path)?;
        let yaml: MapYaml = serde_yaml_ng::from_str(&text).map_err(|e| ScenarioError::Map {
            path: yaml_path.to_path_buf(),
            message: e.to_string(),
        })?;
        let image_path = yaml_path
            .parent()
            .unwrap_or_else(|| Path::new("."))
            .join(&yaml.image);
        let ext = image_path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        if ext != "pgm" {
            return Err(ScenarioError::Map {
                path: yaml_path.to_path_buf(),
                message: format!(
                    "not supported: map image `{}` (only PGM, P2 or P5)",
                    yaml.image
                ),
            });
        }
        let bytes = std::fs::read(&image_path).map_err(|source| ScenarioError::Io {
            path: image_path.clone(),
            source,
        })?;
        let image = parse_pgm(&bytes).map_err(|message| ScenarioError::Map {
            path: image_path.clone(),
            message,
        })?;
        Self::from_image(&image, &yaml, yaml_path)
    }

    /// The boundaries between obstacle and free cells as wall segments; collinear unit edges
    /// are merged into one segment. Outside the grid counts as obstacle, so free cells on the
    /// image border get a wall on their outer side.
    pub fn trace_walls(&self) -> Vec<[Point; 2]> {
        let (w, h) = (self.width as i64, self.height as i64);
        let res = self.resolution;
        let corner = |c: i64, r: i64| {
            Point::new(
                self.origin.x + c as f64 * res,
                self.origin.y + r as f64 * res,
            )
        };
        let mut walls = Vec::new();
        // Horizontal boundaries: the line y = row r separates rows r-1 and r.
        for r in 0..=h {
            let mut run_start: Option<i64> = None;
            for c in 0..=w {
                let edge = c < w && self.cell_blocked(c, r - 1) != self.cell_blocked(c, r);
                match (edge, run_start) {
                    (true, None) => run_start = Some(c),
                    (false, Some(start)) => {
                        walls.push([corner(start, r), corner(c, r)]);
                        run_start = None;
                    }
                    _ => {}
                }
            }
        }
        // Vertical boundaries: the line x = column c separates columns c-1 and c.
        for c in 0..=w {
            let mut run_start: Option<i64> = None;
            for r in 0..=h {
                let edge = r < h && self.cell_blocked(c - 1, r) != self.cell_blocked(c, r);
                match (edge, run_start) {
                    (true, None) => run_start = Some(r),
                    (false, Some(start)) => {
                        walls.push([corner(c, start), corner(c, r)]);
                        run_start = None;
                    }
                    _ => {}
                }
            }
        }
        walls
    }
}

fn read_to_string(path: &Path) -> Result<String, ScenarioError> {
    std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
        path: PathBuf::from(path),
        source,
    })
}

/// Parses a PGM image, ASCII (`P2`) or binary (`P5`, 8 or 16 bits), comments allowed in the
/// header.
pub fn parse_pgm(bytes: &[u8]) -> Result<Pgm, String> {
    let mut pos = 0usize;
    let next_token = |pos: &mut usize| -> Option<String> {
        loop {
            while *pos < bytes.len() && bytes[*pos].is_ascii_whitespace() {
                *pos += 1;
            }
            if *pos < bytes.len() && bytes[*pos] == b'#' {
                while *pos < bytes.len() && bytes[*pos] != b'\n' {
                    *pos += 1;
                }
                continue;
            }
            break;
        }
        let start = *pos;
        while *pos < bytes.len() && !bytes[*pos].is_ascii_whitespace() && bytes[*pos] != b'#' {
            *pos += 1;
        }
        (start < *pos).then(|| String::from_utf8_lossy(&bytes[start..*pos]).into_owned())
    };
    let magic = next_token(&mut pos).ok_or("empty file")?;
    if magic != "P2" && magic != "P5" {
        return Err(format!(
            "not a PGM image (magic `{magic}`, expected P2 or P5)"
        ));
    }
    let header_number = |name: &str, pos: &mut usize| -> Result<usize, String> {
        let token = next_token(pos).ok_or(format!("header ends before {name}"))?;
        token
            .parse::<usize>()
            .map_err(|_| format!("{name}: `{token}` is not a number"))
    };
    let width = header_number("width", &mut pos)?;
    let height = header_number("height", &mut pos)?;
    let max_value = header_number("maxval", &mut pos)?;
    if width == 0 || height == 0 {
        return Err("image has no pixels".into());
    }
    if !(1..=65535).contains(&max_value) {
        return Err(format!("maxval must be in 1..=65535 (got {max_value})"));
    }
    let count = width
        .checked_mul(height)
        .filter(|&n| n <= 100_000_000)
        .ok_or("image too large")?;
    let mut pixels = Vec::with_capacity(count);
    if magic == "P2" {
        for i in 0..count {
            let token =
                next_token(&mut pos).ok_or(format!("{count} pixels expected, found {i}"))?;
            let value: usize = token
                .parse()
                .map_err(|_| format!("pixel {i}: `{token}` is not a number"))?;
            if value > max_value {
                return Err(format!("pixel {i}: {value} exceeds maxval {max_value}"));
            }
            pixels.push(value as u16);
        }
    } else {
        // Exactly one whitespace byte separates the header from the raster.
        pos += 1;
        let bytes_per_pixel = if max_value < 256 { 1 } else { 2 };
        let raster = bytes.get(pos..).unwrap_or(&[]);
        if raster.len() < count * bytes_per_pixel {
            return Err(format!(
                "raster too short: {} bytes for {count} pixels",
                raster.len()
            ));
        }
        for i in 0..count {
            let value = if bytes_per_pixel == 1 {
                u16::from(raster[i])
            } else {
                u16::from_be_bytes([raster[2 * i], raster[2 * i + 1]])
            };
            if usize::from(value) > max_value {
                return Err(format!("pixel {i}: {value} exceeds maxval {max_value}"));
            }
            pixels.push(value);
        }
    }
    Ok(Pgm {
        width,
        height,
        max_value: max_value as u16,
        pixels,
    })
}
