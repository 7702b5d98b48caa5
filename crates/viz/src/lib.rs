//! SVG pictures for tmpnav: a scenario's map (walls, named regions, labelled landmarks), a
//! roadmap, motion plans with 2σ covariance ellipses (semi-axes twice the standard deviations
//! of the x,y block, about 86% of the mass), several routes in distinct colours, and
//! Monte Carlo traces, drawn in metres with axes and a legend (in the spirit of Fig. 3 of
//! Thomas et al.).
//!
//! The API is data-oriented: layers take plain points, index pairs and 2×2 covariances, so
//! the roadmap, simulator and CLI crates need not know each other to draw together. The SVG
//! is written as text; nothing here touches the filesystem except [`Picture::write`].

mod svg;

pub use svg::{Palette, Picture, xy_block};
