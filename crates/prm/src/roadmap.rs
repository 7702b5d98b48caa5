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
        let mut connected = vec![false; nodes.len()];
        for &(a, b) in pairs {
            if a >= nodes.len() || b >= nodes.len() || a == b {
                return Err(PrmError::InvalidQuery(format!("bad connection ({a}, {b})")));
            }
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
        let drives = parallel_map(pairs, threads, |&(a, b)| {
            let drive = |from: NodeId, to: NodeId, key: usize| {
                let visibility = SeenAtHead {
                    space,
                    head: nodes[to].position,
                    seen: &seen_at_node[to],
                };
                EdgeDrive::new(
                    nodes[from].position,
                    nodes[to].position,
                    step_length,
                    update_at,
                    &visibility,
                    key as u64,
                )
            };
            Ok::<_, PrmError>([drive(a, b, 0)?, drive(b, a, 1)?])
        });
        let mut edges = Vec::with_capacity(pairs.len() * 2);
        for (&(a, b), pair) in pairs.iter().zip(drives) {
            let [forth, back] = pair?;
            // The key numbers the directed edge, as its id does.
            let key = edges.len() as u64;
            edges.push(Edge {
                from: a,
                to: b,
                drive: EdgeDrive { key, ..forth },
            });
            edges.push(Edge {
                from: b,
                to: a,
                drive: EdgeDrive {
                    key: key + 1,
                    ..back
                },
            });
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
fn parallel_map<T: Sync, R: Send>(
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
    let tree = RTree::bulk_load(
        nodes
            .iter()
            .enumerate()
            .map(|(i, n)| GeomWithData::new([n.position.x, n.position.y], i))
            .collect(),
    );
    let ids: Vec<NodeId> = (0..nodes.len()).collect();
    let neighbours = parallel_map(&ids, threads, |&i| {
        let node = &nodes[i];
        let query = [node.position.x, node.position.y];
        let distinct = |g: &&GeomWithData<[f64; 2], usize>| {
            g.data != i && nodes[g.data].position != node.position
        };
        match rule {
            Connection::Nearest(k) => tree
                .nearest_neighbor_iter(query)
                .filter(distinct)
                .take(k)
                .map(|g| g.data)
                .collect::<Vec<_>>(),
            Connection::Radius(r) => tree
                .locate_within_distance(query, r * r)
                .filter(distinct)
                .map(|g| g.data)
                .collect(),
        }
    });
    let mut candidates: Vec<(NodeId, NodeId)> = neighbours
        .iter()
        .enumerate()
        .flat_map(|(i, list)| list.iter().map(move |&j| (i.min(j), i.max(j))))
        .collect();
    candidates.sort_unstable();
    candidates.dedup();
    let free = parallel_map(&candidates, threads, |&(a, b)| {
        space.sweep_free(&nodes[a].position, &nodes[b].position)
    });
    candidates
        .into_iter()
        .zip(free)
        .filter_map(|(pair, free)| free.then_some(pair))
        .collect()
}

/// A roadmap's per-edge estimator data (e.g. transfer matrices), prepared on first use:
/// most searches propagate along a small share of the edges. Each edge is prepared at most
/// once, whichever threads ask for it.
#[derive(Debug, Clone)]
pub struct Prepared<E: Estimator> {
    /// The estimator.
    pub estimator: E,
    /// `edges[id]`: what `estimator.prepare` computed (or refused) for edge `id`, once asked.
    pub(crate) edges: Vec<OnceLock<Result<E::Edge, tmpnav_ekf::EkfError>>>,
}

impl<E: Estimator> Prepared<E> {
    /// Estimator data for the edges of `roadmap`, each prepared when first needed
    /// ([`Prepared::prepare_all`] does them all at once, in parallel).
    pub fn new(estimator: E, roadmap: &Roadmap) -> Result<Self, PrmError> {
        Ok(Self {
            estimator,
            edges: (0..roadmap.edges.len()).map(|_| OnceLock::new()).collect(),
        })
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

    fn slot(&self, roadmap: &Roadmap, id: EdgeId) -> &Result<E::Edge, tmpnav_ekf::EkfError> {
        self.edges[id].get_or_init(|| self.estimator.prepare(&roadmap.edges[id].drive))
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
