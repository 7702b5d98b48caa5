//! Connecting roadmap nodes: candidate pairs by the neighbour rule (a grid of nodes for k
//! nearest, an R-tree for ties and radii), swept-disc collision checks, and the door rule
//! of [`crate::sampling::Passage`]s.

use std::sync::OnceLock;

use nalgebra::Point2;
use rstar::{RTree, primitives::GeomWithData};

use crate::{
    NodeId,
    parallel::parallel_map,
    roadmap::{Connection, Node},
    sampling::Passage,
    space::Space,
};

/// Candidate pairs by the neighbour rule, then collision checked; sorted for determinism.
/// Every node is collision free (the sampler placed it so), hence [`Space::sweep_free`].
/// A pair whose straight edge crosses a door's gap away from its centre is dropped
/// ([`Passage::bars`]), so that walks through a door pass through its centre.
pub(crate) fn connect<S: Space + ?Sized>(
    space: &S,
    nodes: &[Node],
    rule: Connection,
    passages: &[Passage],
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
        let (pa, pb) = (&nodes[a].position, &nodes[b].position);
        passages.iter().all(|p| !p.bars(pa, pb)) && space.sweep_free(pa, pb)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::roadmap::NodeKind;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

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
