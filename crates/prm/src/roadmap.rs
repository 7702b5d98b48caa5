//! Building the roadmap: sampling, connection, and the per-edge drive description.

use std::collections::{BTreeSet, VecDeque};
use std::time::{Duration, Instant};

use nalgebra::Point2;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rstar::{RTree, primitives::GeomWithData};
use tmpnav_ekf::{EdgeDrive, Estimator, UpdateAt};

use crate::{
    EdgeId, NodeId, PrmError,
    space::{Space, SpaceVisibility},
};

/// Rejection-sampling draws allowed per requested sample before giving up.
const DRAWS_PER_SAMPLE: usize = 200;
/// Draws allowed per region instantiation (regions are small; a region the disc cannot
/// fit in should fail fast with a clear message, not loop).
const DRAWS_PER_INSTANTIATION: usize = 20_000;

/// How nodes are connected.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Connection {
    /// Each node to its k nearest others (the union makes edges symmetric).
    Nearest(usize),
    /// Every pair closer than this (m).
    Radius(f64),
}

/// Roadmap parameters (the scenario's `planner` section).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadmapConfig {
    /// Samples per m² of free space.
    pub density: f64,
    /// Pose instantiations per region.
    pub instantiations: usize,
    /// Neighbour rule.
    pub connection: Connection,
    /// Longest straight odometry step (m).
    pub step_length: f64,
    /// When the filter applies observations.
    pub update_at: UpdateAt,
    /// Seed of the sampler.
    pub seed: u64,
}

impl RoadmapConfig {
    fn validate(&self) -> Result<(), PrmError> {
        let invalid = |name, reason: String| Err(PrmError::InvalidParameter { name, reason });
        if !self.density.is_finite() || self.density < 0.0 {
            return invalid(
                "density",
                format!("must be finite and >= 0, got {}", self.density),
            );
        }
        if self.instantiations == 0 {
            return invalid("instantiations", "must be at least 1".into());
        }
        match self.connection {
            Connection::Nearest(0) => return invalid("k", "must be at least 1".into()),
            Connection::Radius(r) if !r.is_finite() || r <= 0.0 => {
                return invalid("radius", format!("must be finite and > 0, got {r}"));
            }
            _ => {}
        }
        if !self.step_length.is_finite() || self.step_length <= 0.0 {
            return invalid(
                "step_length",
                format!("must be finite and > 0, got {}", self.step_length),
            );
        }
        Ok(())
    }
}

/// What a node stands for.
#[derive(Debug, Clone, PartialEq)]
pub enum NodeKind {
    /// The start pose's position; also listed as an instantiation of every region that
    /// contains it.
    Start,
    /// A free-space sample.
    Sample,
    /// A pose instantiation of region `0`.
    Instance(usize),
}

/// A roadmap node: a position (the heading at a node is that of the edge that reached it).
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Position (m).
    pub position: Point2<f64>,
    /// What it stands for.
    pub kind: NodeKind,
}

/// A directed edge and how the filters drive it (nominal controls: the steps of `drive`;
/// landmarks observed at its end node, or after each step).
#[derive(Debug, Clone, PartialEq)]
pub struct Edge {
    /// Tail node.
    pub from: NodeId,
    /// Head node.
    pub to: NodeId,
    /// Geometry, steps and observations.
    pub drive: EdgeDrive,
}

impl Edge {
    /// Euclidean length (m).
    pub fn length(&self) -> f64 {
        self.drive.length
    }
}

/// Wall-clock time of each construction phase.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BuildTimings {
    /// Drawing samples and instantiations (includes the free-area computation).
    pub sampling: Duration,
    /// Neighbour queries and edge collision checks.
    pub connection: Duration,
    /// Per-edge drives: steps and landmark visibility.
    pub observations: Duration,
}

/// The roadmap: nodes, directed edges, and the instantiations of each region.
#[derive(Debug, Clone)]
pub struct Roadmap {
    /// Nodes; ids index this.
    pub nodes: Vec<Node>,
    /// Directed edges (each connection gives two); ids index this.
    pub edges: Vec<Edge>,
    /// Outgoing edges per node, nearest head first.
    pub outgoing: Vec<Vec<EdgeId>>,
    /// Instantiation nodes per region, in the space's region order.
    pub instances: Vec<Vec<NodeId>>,
    /// Region names, in the space's order.
    pub region_names: Vec<String>,
    /// The start node.
    pub start: NodeId,
    /// Free area the density was applied to (m²).
    pub free_area: f64,
    /// Construction times.
    pub timings: BuildTimings,
}

fn draw(rng: &mut ChaCha8Rng, lo: &Point2<f64>, hi: &Point2<f64>) -> Point2<f64> {
    Point2::new(
        lo.x + rng.random::<f64>() * (hi.x - lo.x),
        lo.y + rng.random::<f64>() * (hi.y - lo.y),
    )
}

impl Roadmap {
    /// Samples, connects and describes a roadmap of `space` with the start pose at
    /// `start`. Fails with [`PrmError::Unreachable`] when some region has no instantiation
    /// connected to the start.
    pub fn build<S: Space + ?Sized>(
        space: &S,
        config: &RoadmapConfig,
        start: Point2<f64>,
    ) -> Result<Self, PrmError> {
        config.validate()?;
        if !space.disc_free(&start) {
            return Err(PrmError::InvalidQuery(format!(
                "the start position ({}, {}) is not collision free",
                start.x, start.y
            )));
        }
        let clock = Instant::now();
        let free_area = space.free_area();
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let mut nodes = vec![Node {
            position: start,
            kind: NodeKind::Start,
        }];
        let wanted = (config.density * free_area).round() as usize;
        let (lo, hi) = space.sample_bounds();
        let mut draws = 0usize;
        let mut placed = 0usize;
        while placed < wanted {
            if draws >= DRAWS_PER_SAMPLE * wanted {
                return Err(PrmError::Sampling(format!(
                    "placed only {placed} of {wanted} samples in {draws} draws: the free area \
                     ({free_area:.2} m²) seems inconsistent with the collision test"
                )));
            }
            draws += 1;
            let p = draw(&mut rng, &lo, &hi);
            if space.disc_free(&p) {
                nodes.push(Node {
                    position: p,
                    kind: NodeKind::Sample,
                });
                placed += 1;
            }
        }
        for region in 0..space.region_count() {
            let (rlo, rhi) = space.region_bounds(region);
            for i in 0..config.instantiations {
                let found = (0..DRAWS_PER_INSTANTIATION).find_map(|_| {
                    let p = draw(&mut rng, &rlo, &rhi);
                    (space.region_contains(region, &p) && space.disc_free(&p)).then_some(p)
                });
                let Some(p) = found else {
                    return Err(PrmError::Sampling(format!(
                        "region `{}`: no collision-free position for instantiation {} in {} \
                         draws (is the region smaller than the robot disc, or inside a wall?)",
                        space.region_name(region),
                        i + 1,
                        DRAWS_PER_INSTANTIATION
                    )));
                };
                nodes.push(Node {
                    position: p,
                    kind: NodeKind::Instance(region),
                });
            }
        }
        let sampling = clock.elapsed();

        let clock = Instant::now();
        let pairs = connect(space, &nodes, config.connection);
        let connection = clock.elapsed();

        let mut roadmap = Self::from_nodes(
            space,
            nodes,
            0,
            &pairs,
            config.step_length,
            config.update_at,
        )?;
        roadmap.free_area = free_area;
        roadmap.timings.sampling = sampling;
        roadmap.timings.connection = connection;
        roadmap.check_reachable()?;
        Ok(roadmap)
    }

    /// A roadmap from given nodes and undirected connections (not collision checked: the
    /// caller vouches for them), e.g. for tests or another motion planner's graph.
    pub fn from_nodes<S: Space + ?Sized>(
        space: &S,
        nodes: Vec<Node>,
        start: NodeId,
        pairs: &[(NodeId, NodeId)],
        step_length: f64,
        update_at: UpdateAt,
    ) -> Result<Self, PrmError> {
        if start >= nodes.len() {
            return Err(PrmError::InvalidQuery(format!(
                "start node {start} out of range"
            )));
        }
        let clock = Instant::now();
        let visibility = SpaceVisibility(space);
        let mut edges = Vec::with_capacity(pairs.len() * 2);
        for &(a, b) in pairs {
            if a >= nodes.len() || b >= nodes.len() || a == b {
                return Err(PrmError::InvalidQuery(format!("bad connection ({a}, {b})")));
            }
            for (from, to) in [(a, b), (b, a)] {
                let key = edges.len() as u64;
                let drive = EdgeDrive::new(
                    nodes[from].position,
                    nodes[to].position,
                    step_length,
                    update_at,
                    &visibility,
                    key,
                )?;
                edges.push(Edge { from, to, drive });
            }
        }
        let mut outgoing = vec![Vec::new(); nodes.len()];
        for (id, e) in edges.iter().enumerate() {
            outgoing[e.from].push(id);
        }
        for list in &mut outgoing {
            list.sort_by(|&x, &y| {
                edges[x]
                    .length()
                    .total_cmp(&edges[y].length())
                    .then(edges[x].to.cmp(&edges[y].to))
            });
        }
        let regions = space.region_count();
        let mut instances = vec![Vec::new(); regions];
        for (id, node) in nodes.iter().enumerate() {
            match node.kind {
                NodeKind::Instance(r) if r < regions => instances[r].push(id),
                NodeKind::Instance(r) => {
                    return Err(PrmError::InvalidQuery(format!("node {id}: no region {r}")));
                }
                NodeKind::Start => {
                    for (r, list) in instances.iter_mut().enumerate() {
                        if space.region_contains(r, &node.position) {
                            list.push(id);
                        }
                    }
                }
                NodeKind::Sample => {}
            }
        }
        let observations = clock.elapsed();
        Ok(Self {
            nodes,
            edges,
            outgoing,
            instances,
            region_names: (0..regions)
                .map(|r| space.region_name(r).to_owned())
                .collect(),
            start,
            free_area: space.free_area(),
            timings: BuildTimings {
                observations,
                ..BuildTimings::default()
            },
        })
    }

    /// Nodes reachable from `from` (breadth-first over directed edges).
    pub fn reachable_from(&self, from: NodeId) -> Vec<bool> {
        let mut seen = vec![false; self.nodes.len()];
        let mut queue = VecDeque::from([from]);
        seen[from] = true;
        while let Some(u) = queue.pop_front() {
            for &e in &self.outgoing[u] {
                let v = self.edges[e].to;
                if !seen[v] {
                    seen[v] = true;
                    queue.push_back(v);
                }
            }
        }
        seen
    }

    /// Fails when a region has no instantiation reachable from the start.
    pub fn check_reachable(&self) -> Result<(), PrmError> {
        let seen = self.reachable_from(self.start);
        let regions: Vec<String> = self
            .instances
            .iter()
            .zip(&self.region_names)
            .filter(|(list, _)| !list.iter().any(|&n| seen[n]))
            .map(|(_, name)| name.clone())
            .collect();
        if regions.is_empty() {
            Ok(())
        } else {
            Err(PrmError::Unreachable { regions })
        }
    }

    /// The directed edge `a → b`, if connected.
    pub fn edge_between(&self, a: NodeId, b: NodeId) -> Option<EdgeId> {
        self.outgoing
            .get(a)?
            .iter()
            .copied()
            .find(|&e| self.edges[e].to == b)
    }

    /// Index of the region called `name` (case-insensitive, like PDDL names).
    pub fn region_index(&self, name: &str) -> Option<usize> {
        self.region_names
            .iter()
            .position(|n| n.eq_ignore_ascii_case(name))
    }

    /// Number of undirected connections.
    pub fn connection_count(&self) -> usize {
        self.edges.len() / 2
    }
}

/// Candidate pairs by the neighbour rule, then collision checked; sorted for determinism.
fn connect<S: Space + ?Sized>(
    space: &S,
    nodes: &[Node],
    rule: Connection,
) -> Vec<(NodeId, NodeId)> {
    let tree = RTree::bulk_load(
        nodes
            .iter()
            .enumerate()
            .map(|(i, n)| GeomWithData::new([n.position.x, n.position.y], i))
            .collect(),
    );
    let mut candidates = BTreeSet::new();
    for (i, node) in nodes.iter().enumerate() {
        let query = [node.position.x, node.position.y];
        let mut add = |j: NodeId| {
            if j != i && nodes[j].position != node.position {
                candidates.insert((i.min(j), i.max(j)));
            }
        };
        match rule {
            Connection::Nearest(k) => {
                tree.nearest_neighbor_iter(query)
                    .filter(|g| g.data != i && nodes[g.data].position != node.position)
                    .take(k)
                    .for_each(|g| add(g.data));
            }
            Connection::Radius(r) => {
                tree.locate_within_distance(query, r * r)
                    .for_each(|g| add(g.data));
            }
        }
    }
    candidates
        .into_iter()
        .filter(|&(a, b)| space.path_free(&nodes[a].position, &nodes[b].position))
        .collect()
}

/// A roadmap's per-edge estimator data (e.g. transfer matrices), prepared once.
#[derive(Debug, Clone)]
pub struct Prepared<E: Estimator> {
    /// The estimator.
    pub estimator: E,
    /// `edges[id]`: what `estimator.prepare` computed for edge `id`.
    pub edges: Vec<E::Edge>,
}

impl<E: Estimator> Prepared<E> {
    /// Prepares every edge of `roadmap`.
    pub fn new(estimator: E, roadmap: &Roadmap) -> Result<Self, PrmError> {
        let edges = roadmap
            .edges
            .iter()
            .map(|e| estimator.prepare(&e.drive))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self { estimator, edges })
    }

    /// Propagates `belief` along edge `id`.
    pub fn propagate(
        &self,
        roadmap: &Roadmap,
        belief: &tmpnav_ekf::Belief,
        id: EdgeId,
    ) -> tmpnav_ekf::Belief {
        self.estimator
            .propagate(belief, &roadmap.edges[id].drive, &self.edges[id])
    }
}
