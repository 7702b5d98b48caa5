//! The roadmap: its nodes and directed edges, how a build puts them together (sampling in
//! [`crate::sampling`], connection in [`crate::connect`]), the per-edge drive description,
//! and queries on the graph.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use nalgebra::Point2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tmpnav_ekf::{EdgeDrive, LandmarkVisibility, UpdateAt};

pub use crate::parallel::default_threads;
use crate::{
    EdgeId, NodeId, PrmError, connect::connect, parallel::parallel_map, sampling,
    sampling::Passage, space::Space,
};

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
    /// Gaps between walls up to this wide (m) get passage nodes ([`crate::sampling`]):
    /// door centres with a node on each side, corridor axes; 0: uniform samples only.
    pub passage_width: f64,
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
        if !self.passage_width.is_finite() || self.passage_width < 0.0 {
            return invalid(
                "passage_width",
                format!("must be finite and >= 0, got {}", self.passage_width),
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
    /// A passage node: a door's or a corridor's centre, or a point on a door's axis
    /// ([`crate::sampling::Passage`]).
    Passage,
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
    /// The narrow passages found, whose nodes are the [`NodeKind::Passage`] ones (empty
    /// for the uniform sampler); edges cross a door's gap only near its centre.
    pub passages: Vec<Passage>,
    /// Free area the density was applied to (m²).
    pub free_area: f64,
    /// Construction times.
    pub timings: BuildTimings,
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
        Self::build_with_threads(space, config, start, default_threads())
    }

    /// [`Roadmap::build`] with the collision checks and edge drives spread over `threads`
    /// threads (at least one). The roadmap is the same for every thread count: work is
    /// split into contiguous chunks whose results are joined in order.
    pub fn build_with_threads<S: Space + ?Sized>(
        space: &S,
        config: &RoadmapConfig,
        start: Point2<f64>,
        threads: usize,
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
        let wanted = (config.density * free_area).round() as usize;
        let samples = sampling::uniform(space, &mut rng, wanted, free_area)?;
        let instances = sampling::instantiations(space, &mut rng, config.instantiations)?;
        let passages = sampling::passages(space, config.passage_width, config.seed, threads);
        let mut nodes = vec![Node {
            position: start,
            kind: NodeKind::Start,
        }];
        nodes.extend(samples.into_iter().map(|position| Node {
            position,
            kind: NodeKind::Sample,
        }));
        nodes.extend(instances.into_iter().map(|(region, position)| Node {
            position,
            kind: NodeKind::Instance(region),
        }));
        nodes.extend(
            sampling::passage_nodes(space, &passages)
                .into_iter()
                .map(|position| Node {
                    position,
                    kind: NodeKind::Passage,
                }),
        );
        let sampling = clock.elapsed();

        let clock = Instant::now();
        let pairs = connect(space, &nodes, config.connection, &passages, threads);
        let connection = clock.elapsed();

        let mut roadmap = Self::from_nodes_with_threads(
            space,
            nodes,
            0,
            &pairs,
            config.step_length,
            config.update_at,
            threads,
        )?;
        roadmap.free_area = free_area;
        roadmap.passages = passages;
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
        Self::from_nodes_with_threads(
            space,
            nodes,
            start,
            pairs,
            step_length,
            update_at,
            default_threads(),
        )
    }

    fn from_nodes_with_threads<S: Space + ?Sized>(
        space: &S,
        nodes: Vec<Node>,
        start: NodeId,
        pairs: &[(NodeId, NodeId)],
        step_length: f64,
        update_at: UpdateAt,
        threads: usize,
    ) -> Result<Self, PrmError> {
        if start >= nodes.len() {
            return Err(PrmError::InvalidQuery(format!(
                "start node {start} out of range"
            )));
        }
        let clock = Instant::now();
        // Errors are reported for the first bad pair in order, as a one-pair-at-a-time loop
        // would: drives are made for the pairs before the first malformed one only, and a
        // drive's own error there comes first.
        let well_formed = pairs
            .iter()
            .position(|&(a, b)| a >= nodes.len() || b >= nodes.len() || a == b)
            .unwrap_or(pairs.len());
        let mut connected = vec![false; nodes.len()];
        for &(a, b) in &pairs[..well_formed] {
            connected[a] = true;
            connected[b] = true;
        }
        // Every edge ends with the landmarks seen from its head node; a node heads about 2k
        // edges, so its visibility (line-of-sight ray casts) is computed once, here.
        let ids: Vec<NodeId> = (0..nodes.len()).collect();
        let seen_at_node = parallel_map(&ids, threads, |&id| {
            let mut seen = Vec::new();
            if connected[id] {
                space.visible_landmarks(&nodes[id].position, &mut seen);
            }
            seen
        });
        let pair_ids: Vec<usize> = (0..well_formed).collect();
        let edge_pairs = parallel_map(&pair_ids, threads, |&i| {
            let (a, b) = pairs[i];
            // The key numbers the directed edge, as its id does.
            let edge = |from: NodeId, to: NodeId, key: usize| {
                let visibility = SeenAtHead {
                    space,
                    head: nodes[to].position,
                    seen: &seen_at_node[to],
                };
                let drive = EdgeDrive::new(
                    nodes[from].position,
                    nodes[to].position,
                    step_length,
                    update_at,
                    &visibility,
                    key as u64,
                )?;
                Ok::<_, PrmError>(Edge { from, to, drive })
            };
            Ok::<_, PrmError>([edge(a, b, 2 * i)?, edge(b, a, 2 * i + 1)?])
        });
        let edges = edge_pairs
            .into_iter()
            .collect::<Result<Vec<[Edge; 2]>, _>>()?
            .into_flattened();
        if let Some(&(a, b)) = pairs.get(well_formed) {
            return Err(PrmError::InvalidQuery(format!("bad connection ({a}, {b})")));
        }
        let mut degree = vec![0usize; nodes.len()];
        for e in &edges {
            degree[e.from] += 1;
        }
        let mut outgoing: Vec<Vec<EdgeId>> = degree.into_iter().map(Vec::with_capacity).collect();
        for (id, e) in edges.iter().enumerate() {
            outgoing[e.from].push(id);
        }
        // Nearest head first, then by head, then by id (the order a stable sort by length
        // and head gives); keys gathered once rather than looked up in every comparison.
        let mut keyed: Vec<(f64, NodeId, EdgeId)> = Vec::new();
        for list in &mut outgoing {
            keyed.clear();
            keyed.extend(
                list.iter()
                    .map(|&id| (edges[id].length(), edges[id].to, id)),
            );
            keyed.sort_unstable_by(|a, b| {
                a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2))
            });
            list.clear();
            list.extend(keyed.iter().map(|k| k.2));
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
                NodeKind::Sample | NodeKind::Passage => {}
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
            passages: Vec::new(),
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

/// A space's landmark visibility with the answer at one node (an edge's head) known.
struct SeenAtHead<'a, S: ?Sized> {
    space: &'a S,
    head: Point2<f64>,
    seen: &'a [Point2<f64>],
}

impl<S: Space + ?Sized> LandmarkVisibility for SeenAtHead<'_, S> {
    fn visible_from(&self, position: &Point2<f64>, out: &mut Vec<Point2<f64>>) {
        if *position == self.head {
            out.extend_from_slice(self.seen);
        } else {
            self.space.visible_landmarks(position, out);
        }
    }
}
