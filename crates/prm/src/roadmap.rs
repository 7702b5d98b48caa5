//! Building the roadmap: sampling, connection, and the per-edge drive description.

use std::collections::VecDeque;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use nalgebra::Point2;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rstar::{RTree, primitives::GeomWithData};
use tmpnav_ekf::{EdgeDrive, Estimator, LandmarkVisibility, UpdateAt};

use crate::{EdgeId, NodeId, PrmError, space::Space};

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
                    (space.instantiable(region, &p) && space.disc_free(&p)).then_some(p)
                });
                let Some(p) = found else {
                    return Err(PrmError::Sampling(format!(
                        "region `{}`: no collision-free position at least {} m inside it for \
                         instantiation {} in {} draws (is the region smaller than the robot \
                         disc and twice planner.goal_margin, or inside a wall?)",
                        space.region_name(region),
                        space.instantiation_margin(),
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
        let pairs = connect(space, &nodes, config.connection, threads);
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

/// The number of threads [`Roadmap::build`] uses: what the machine offers.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
}

/// Fewest items worth a thread of their own (spawning one costs tens of microseconds).
const MIN_ITEMS_PER_THREAD: usize = 512;

/// `items.iter().map(f).collect()` over up to `threads` scoped threads, in contiguous
/// chunks joined in order, so the result does not depend on the thread count. Scoped
/// threads, not a pool: the roadmap is built inside plugins that may be unloaded, and no
/// thread may outlive the call.
pub(crate) fn parallel_map<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    f: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    let threads = threads.min(items.len() / MIN_ITEMS_PER_THREAD).max(1);
    if threads == 1 {
        return items.iter().map(f).collect();
    }
    let chunk = items.len().div_ceil(threads);
    let f = &f;
    std::thread::scope(|scope| {
        let workers: Vec<_> = items
            .chunks(chunk)
            .skip(1)
            .map(|part| scope.spawn(move || part.iter().map(f).collect::<Vec<R>>()))
            .collect();
        let mut out: Vec<R> = Vec::with_capacity(items.len());
        out.extend(items[..chunk].iter().map(f));
        for worker in workers {
            match worker.join() {
                Ok(part) => out.extend(part),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        }
        out
    })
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

/// Candidate pairs by the neighbour rule, then collision checked; sorted for determinism.
/// Every node is collision free (the sampler placed it so), hence [`Space::sweep_free`].
fn connect<S: Space + ?Sized>(
    space: &S,
    nodes: &[Node],
    rule: Connection,
    threads: usize,
) -> Vec<(NodeId, NodeId)> {
    let tree = OnceLock::new();
    let tree = || {
        tree.get_or_init(|| {
            RTree::bulk_load(
                nodes
                    .iter()
                    .enumerate()
                    .map(|(i, n)| GeomWithData::new([n.position.x, n.position.y], i))
                    .collect(),
            )
        })
    };
    let grid = match rule {
        Connection::Nearest(k) => NodeGrid::new(nodes, k),
        Connection::Radius(_) => None,
    };
    let ids: Vec<NodeId> = (0..nodes.len()).collect();
    let neighbours = parallel_map(&ids, threads, |&i| {
        let node = &nodes[i];
        let query = [node.position.x, node.position.y];
        let distinct = |g: &&GeomWithData<[f64; 2], usize>| {
            g.data != i && nodes[g.data].position != node.position
        };
        match rule {
            Connection::Nearest(k) => grid
                .as_ref()
                .and_then(|grid| grid.nearest(nodes, i, k))
                .unwrap_or_else(|| {
                    tree()
                        .nearest_neighbor_iter(query)
                        .filter(distinct)
                        .take(k)
                        .map(|g| g.data)
                        .collect()
                }),
            Connection::Radius(r) => tree()
                .locate_within_distance(query, r * r)
                .filter(distinct)
                .map(|g| g.data)
                .collect(),
        }
    });
    // The pairs (a, b), a < b, sorted and without repeats: bucketed by a, then each small
    // bucket sorted (cheaper than sorting all of them at once).
    let mut start = vec![0usize; nodes.len() + 1];
    for (i, list) in neighbours.iter().enumerate() {
        for &j in list {
            start[i.min(j) + 1] += 1;
        }
    }
    for a in 0..nodes.len() {
        start[a + 1] += start[a];
    }
    let mut fill = start.clone();
    let mut partners = vec![0; start[nodes.len()]];
    for (i, list) in neighbours.iter().enumerate() {
        for &j in list {
            let a = i.min(j);
            partners[fill[a]] = i.max(j);
            fill[a] += 1;
        }
    }
    let mut candidates: Vec<(NodeId, NodeId)> = Vec::with_capacity(partners.len());
    for a in 0..nodes.len() {
        let bucket = &mut partners[start[a]..start[a + 1]];
        bucket.sort_unstable();
        let mut last = None;
        for &b in bucket.iter() {
            if last != Some(b) {
                candidates.push((a, b));
                last = Some(b);
            }
        }
    }
    let free = parallel_map(&candidates, threads, |&(a, b)| {
        space.sweep_free(&nodes[a].position, &nodes[b].position)
    });
    candidates
        .into_iter()
        .zip(free)
        .filter_map(|(pair, free)| free.then_some(pair))
        .collect()
}

/// Relative gap below which the k-th and (k+1)-th nearest count as tied: the grid and the
/// R-tree could then pick different k-th neighbours, so the R-tree decides.
const NEAR_TIE: f64 = 1e-12;
/// Relative margin on the grid's stopping distance, far above the rounding of cell bounds.
const CELL_MARGIN: f64 = 1e-9;

/// The nodes bucketed into square cells of about (k + 1) / 4 nodes each, for k-nearest
/// queries that visit only the rings of cells around the query: the same neighbours as the
/// R-tree's nearest-neighbour iterator, at a fraction of its cost. A query whose k-th and
/// (k+1)-th neighbours are (nearly) equally far gets no answer, and the caller asks the
/// R-tree, so a tie is always broken the same way.
struct NodeGrid {
    origin: Point2<f64>,
    cell: f64,
    columns: usize,
    rows: usize,
    /// `starts[i]..starts[i + 1]` indexes `members` for cell `i = row * columns + column`.
    starts: Vec<usize>,
    members: Vec<NodeId>,
}

impl NodeGrid {
    fn new(nodes: &[Node], k: usize) -> Option<Self> {
        let first = nodes.first()?.position;
        let (mut lo, mut hi) = (first, first);
        for n in nodes {
            lo = lo.inf(&n.position);
            hi = hi.sup(&n.position);
        }
        let (width, height) = (hi.x - lo.x, hi.y - lo.y);
        let side = width.max(height);
        let cell = (width.max(side / 1024.0) * height.max(side / 1024.0) * (k + 1) as f64
            / (4.0 * nodes.len() as f64))
            .sqrt()
            .max(side / 1024.0);
        if !(cell.is_finite() && cell > 0.0) {
            return None;
        }
        let columns = (width / cell) as usize + 1;
        let rows = (height / cell) as usize + 1;
        let mut grid = NodeGrid {
            origin: lo,
            cell,
            columns,
            rows,
            starts: vec![0; columns * rows + 1],
            members: vec![0; nodes.len()],
        };
        let cells: Vec<usize> = nodes
            .iter()
            .map(|n| {
                let (c, r) = grid.cell_of(&n.position);
                r * columns + c
            })
            .collect();
        for &i in &cells {
            grid.starts[i + 1] += 1;
        }
        for i in 0..columns * rows {
            grid.starts[i + 1] += grid.starts[i];
        }
        let mut fill = grid.starts.clone();
        for (id, &i) in cells.iter().enumerate() {
            grid.members[fill[i]] = id;
            fill[i] += 1;
        }
        Some(grid)
    }

    fn cell_of(&self, p: &Point2<f64>) -> (usize, usize) {
        let c = ((p.x - self.origin.x) / self.cell).max(0.0) as usize;
        let r = ((p.y - self.origin.y) / self.cell).max(0.0) as usize;
        (c.min(self.columns - 1), r.min(self.rows - 1))
    }

    /// The k nearest nodes to node `i` other than those at its position, or `None` when the
    /// k-th is nearly tied with the next.
    fn nearest(&self, nodes: &[Node], i: NodeId, k: usize) -> Option<Vec<NodeId>> {
        let q = nodes[i].position;
        let (cq, rq) = self.cell_of(&q);
        let mut found: Vec<(f64, NodeId)> = Vec::with_capacity(4 * (k + 1));
        let mut ring = 0usize;
        loop {
            let (c0, c1) = (cq.saturating_sub(ring), (cq + ring).min(self.columns - 1));
            let (r0, r1) = (rq.saturating_sub(ring), (rq + ring).min(self.rows - 1));
            let mut visit = |r: usize, c: usize| {
                let cell = r * self.columns + c;
                for &j in &self.members[self.starts[cell]..self.starts[cell + 1]] {
                    let p = nodes[j].position;
                    if j != i && p != q {
                        let (dx, dy) = (p.x - q.x, p.y - q.y);
                        found.push((dx * dx + dy * dy, j));
                    }
                }
            };
            // The cells at Chebyshev distance `ring` from the query's: whole first and last
            // rows, the two end cells of the rows between.
            for r in r0..=r1 {
                if r + ring == rq || r == rq + ring {
                    (c0..=c1).for_each(|c| visit(r, c));
                } else {
                    if cq >= ring {
                        visit(r, cq - ring);
                    }
                    if cq + ring < self.columns {
                        visit(r, cq + ring);
                    }
                }
            }
            // Every node not yet visited is at least `reach` from the query.
            let mut reach = f64::INFINITY;
            if c0 > 0 {
                reach = reach.min(q.x - (self.origin.x + c0 as f64 * self.cell));
            }
            if c1 + 1 < self.columns {
                reach = reach.min(self.origin.x + (c1 + 1) as f64 * self.cell - q.x);
            }
            if r0 > 0 {
                reach = reach.min(q.y - (self.origin.y + r0 as f64 * self.cell));
            }
            if r1 + 1 < self.rows {
                reach = reach.min(self.origin.y + (r1 + 1) as f64 * self.cell - q.y);
            }
            let complete = reach == f64::INFINITY;
            // Done once k + 1 nodes are nearer than anything unvisited can be (counted
            // first: cheaper than selecting when the answer is "not yet").
            let sure = reach * reach * (1.0 - CELL_MARGIN);
            let settled =
                complete || (reach > 0.0 && found.iter().filter(|f| f.0 < sure).nth(k).is_some());
            if settled && found.len() > k {
                found.select_nth_unstable_by(k, |a, b| a.0.total_cmp(&b.0));
                let next = found[k].0;
                let kth = found[..k]
                    .iter()
                    .map(|f| f.0)
                    .fold(f64::NEG_INFINITY, f64::max);
                if next - kth <= NEAR_TIE * next {
                    return None;
                }
                return Some(found[..k].iter().map(|f| f.1).collect());
            } else if complete {
                return Some(found.into_iter().map(|f| f.1).collect());
            }
            ring += 1;
        }
    }
}

/// One edge's prepared data, or why the estimator refused the edge.
type Slot<E> = Result<<E as Estimator>::Edge, tmpnav_ekf::EkfError>;

/// A roadmap's per-edge estimator data (e.g. transfer matrices), prepared on first use:
/// most searches propagate along a small share of the edges. Each edge is prepared at most
/// once, whichever threads ask for it.
#[derive(Debug, Clone)]
pub struct Prepared<E: Estimator> {
    /// The estimator.
    pub estimator: E,
    /// `edges[id]`: what `estimator.prepare` computed (or refused) for edge `id`, once asked;
    /// boxed so that the slots of edges never asked for cost a pointer, not a transfer
    /// (a few MB a roadmap to allocate and touch at every `create`).
    // Spelt out, not `Slot<E>`: derive only bounds `E::Edge` when it sees the projection.
    #[allow(clippy::type_complexity)]
    pub(crate) edges: Vec<OnceLock<Box<Result<E::Edge, tmpnav_ekf::EkfError>>>>,
    /// The collision-risk model the searches price edges with (none: every edge has
    /// risk 0 and a search's collision budget is never reached).
    pub risk: Option<std::sync::Arc<crate::risk::RiskModel>>,
}

impl<E: Estimator> Prepared<E> {
    /// Estimator data for the edges of `roadmap`, each prepared when first needed
    /// ([`Prepared::prepare_all`] does them all at once, in parallel).
    pub fn new(estimator: E, roadmap: &Roadmap) -> Result<Self, PrmError> {
        Ok(Self {
            estimator,
            edges: (0..roadmap.edges.len()).map(|_| OnceLock::new()).collect(),
            risk: None,
        })
    }

    /// This data with a collision-risk model for the searches to use.
    pub fn with_risk(mut self, risk: std::sync::Arc<crate::risk::RiskModel>) -> Self {
        self.risk = Some(risk);
        self
    }

    /// The collision-risk bound of driving edge `id` from `belief` ([`crate::risk`]); 0
    /// without a risk model.
    pub fn risk(&self, roadmap: &Roadmap, belief: &tmpnav_ekf::Belief, id: EdgeId) -> f64 {
        self.risk
            .as_ref()
            .map_or(0.0, |r| r.edge_risk(roadmap, belief, id))
    }

    /// Number of edges (prepared or not).
    pub fn len(&self) -> usize {
        self.edges.len()
    }

    /// Whether there are no edges.
    pub fn is_empty(&self) -> bool {
        self.edges.is_empty()
    }

    /// Number of edges prepared so far.
    pub fn prepared_count(&self) -> usize {
        self.edges.iter().filter(|e| e.get().is_some()).count()
    }

    fn slot(&self, roadmap: &Roadmap, id: EdgeId) -> &Slot<E> {
        self.edges[id].get_or_init(|| Box::new(self.estimator.prepare(&roadmap.edges[id].drive)))
    }

    /// The data of edge `id`, prepared now if it was not yet; the estimator's refusal if it
    /// refused the edge.
    pub fn edge(&self, roadmap: &Roadmap, id: EdgeId) -> Result<&E::Edge, PrmError> {
        self.slot(roadmap, id)
            .as_ref()
            .map_err(|e| e.clone().into())
    }

    /// Prepares every edge not prepared yet, over [`default_threads`] threads; the first
    /// refusal (by edge id), if any. For searches that will touch every edge anyway.
    pub fn prepare_all(&self, roadmap: &Roadmap) -> Result<(), PrmError>
    where
        E: Sync,
    {
        self.prepare_all_with_threads(roadmap, default_threads())
    }

    /// [`Prepared::prepare_all`] over `threads` threads (the data do not depend on it).
    pub fn prepare_all_with_threads(
        &self,
        roadmap: &Roadmap,
        threads: usize,
    ) -> Result<(), PrmError>
    where
        E: Sync,
    {
        let ids: Vec<EdgeId> = (0..self.edges.len()).collect();
        parallel_map(&ids, threads, |&id| self.slot(roadmap, id).is_ok())
            .iter()
            .position(|ok| !ok)
            .map_or(Ok(()), |id| self.edge(roadmap, id).map(|_| ()))
    }

    /// Propagates `belief` along edge `id` (an edge the estimator refused to prepare is
    /// propagated without its data: the same belief, the slow way).
    pub fn propagate(
        &self,
        roadmap: &Roadmap,
        belief: &tmpnav_ekf::Belief,
        id: EdgeId,
    ) -> tmpnav_ekf::Belief {
        let drive = &roadmap.edges[id].drive;
        match self.slot(roadmap, id) {
            Ok(edge) => self.estimator.propagate(belief, drive, edge),
            Err(_) => self.estimator.propagate_unprepared(belief, drive),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nodes_at(points: impl IntoIterator<Item = (f64, f64)>) -> Vec<Node> {
        points
            .into_iter()
            .map(|(x, y)| Node {
                position: Point2::new(x, y),
                kind: NodeKind::Sample,
            })
            .collect()
    }

    /// The R-tree's answer as a sorted set (the oracle the grid must reproduce).
    fn by_tree(
        tree: &RTree<GeomWithData<[f64; 2], usize>>,
        nodes: &[Node],
        i: NodeId,
        k: usize,
    ) -> Vec<NodeId> {
        let q = nodes[i].position;
        let mut out: Vec<NodeId> = tree
            .nearest_neighbor_iter([q.x, q.y])
            .filter(|g| g.data != i && nodes[g.data].position != q)
            .take(k)
            .map(|g| g.data)
            .collect();
        out.sort_unstable();
        out
    }

    /// Returns how many queries the grid answered itself.
    fn check_grid(nodes: &[Node], k: usize) -> usize {
        let grid = NodeGrid::new(nodes, k).expect("a grid");
        let tree = RTree::bulk_load(
            nodes
                .iter()
                .enumerate()
                .map(|(i, n)| GeomWithData::new([n.position.x, n.position.y], i))
                .collect(),
        );
        let mut answered = 0;
        for i in 0..nodes.len() {
            if let Some(mut got) = grid.nearest(nodes, i, k) {
                got.sort_unstable();
                assert_eq!(got, by_tree(&tree, nodes, i, k), "node {i}, k = {k}");
                answered += 1;
            }
        }
        answered
    }

    #[test]
    fn grid_neighbours_are_the_r_tree_neighbours() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        // Uniform, clustered (a dense blob in a sparse field), and on a line.
        let mut uniform: Vec<(f64, f64)> = (0..600)
            .map(|_| (rng.random::<f64>() * 30.0, rng.random::<f64>() * 20.0))
            .collect();
        uniform.push(uniform[5]);
        uniform.push(uniform[5]);
        let blob: Vec<(f64, f64)> = (0..400)
            .map(|i| {
                if i < 300 {
                    (10.0 + rng.random::<f64>(), 5.0 + rng.random::<f64>())
                } else {
                    (rng.random::<f64>() * 100.0, rng.random::<f64>() * 100.0)
                }
            })
            .collect();
        let line: Vec<(f64, f64)> = (0..200)
            .map(|_| (rng.random::<f64>() * 50.0, 2.0))
            .collect();
        for points in [uniform, blob, line] {
            let nodes = nodes_at(points);
            for k in [1, 5, 20, 2000] {
                let answered = check_grid(&nodes, k);
                assert!(
                    answered > nodes.len() / 2,
                    "k = {k}: only {answered} answered"
                );
            }
        }
    }

    #[test]
    fn grid_leaves_ties_to_the_r_tree() {
        // A lattice: most k-th neighbours are tied with the next.
        let lattice = nodes_at((0..20).flat_map(|x| (0..20).map(move |y| (x as f64, y as f64))));
        let answered = check_grid(&lattice, 4);
        assert!(
            answered < lattice.len(),
            "every lattice query answered despite ties"
        );
        let grid = NodeGrid::new(&lattice, 4).expect("a grid");
        // The centre's four nearest are at distance 1 and the next at √2: no tie.
        assert!(grid.nearest(&lattice, 10 * 20 + 10, 4).is_some());
        // Its fifth nearest ties with three more at √2.
        assert!(grid.nearest(&lattice, 10 * 20 + 10, 5).is_none());
        // All nodes at one position: nothing to connect, and no grid is needed.
        let same = nodes_at([(1.0, 1.0); 5]);
        if let Some(grid) = NodeGrid::new(&same, 3) {
            assert_eq!(grid.nearest(&same, 0, 3), Some(vec![]));
        }
    }
}
