//! Oracle tests of the searches on small random roadmaps: brute-force enumeration of every
//! walk up to a bounded number of edges, and of every simple path.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::{Matrix3, Point2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tmpnav_ekf::{Belief, Models, MotionNoise, SensorNoise, StepEkf, TransferEstimator, UpdateAt};
use tmpnav_prm::{
    BfsTree, CostFloors, ExactOptions, MotionCost, Node, NodeKind, OpenField, PathLength, Prepared,
    Query, RegionOutcome, Roadmap, Uncertainty, UncertaintyAndDistance, bfs, bfs_on_tree, exact,
    pareto_with, search::evaluate_walk, shortest_length,
};

/// Walks longer than this are not enumerated.
const WALK_EDGES: usize = 6;

/// Returns an error describing the failed condition (and optional message).
macro_rules! ensure {
    ($cond:expr) => {
        if $cond {
        } else {
            return Err(format!("failed: {}", stringify!($cond)));
        }
    };
    ($cond:expr, $($fmt:tt)+) => {
        if $cond {
        } else {
            return Err(format!($($fmt)+));
        }
    };
}

struct Case {
    roadmap: Roadmap,
    prepared: Prepared<TransferEstimator>,
    query: Query,
}

/// A connected random roadmap of 5–12 nodes in a 10 m field with 0–3 landmarks and three
/// regions of 1–3 instantiations each.
fn random_case(seed: u64, update_at: UpdateAt) -> Case {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = 5 + (rng.random::<u64>() % 8) as usize;
    let mut nodes = vec![Node {
        position: Point2::new(5.0, 5.0),
        kind: NodeKind::Start,
    }];
    let mut regions = Vec::new();
    for r in 0..3 {
        let c = Point2::new(
            1.0 + 8.0 * rng.random::<f64>(),
            1.0 + 8.0 * rng.random::<f64>(),
        );
        regions.push((
            format!("r{r}"),
            (
                c - nalgebra::Vector2::new(0.6, 0.6),
                c + nalgebra::Vector2::new(0.6, 0.6),
            ),
        ));
    }
    while nodes.len() < n {
        let pick = rng.random::<u64>() % 4;
        let (p, kind) = if pick < 3 {
            let (lo, _) = regions[pick as usize].1;
            let p = Point2::new(
                lo.x + 1.2 * rng.random::<f64>(),
                lo.y + 1.2 * rng.random::<f64>(),
            );
            (p, NodeKind::Instance(pick as usize))
        } else {
            (
                Point2::new(10.0 * rng.random::<f64>(), 10.0 * rng.random::<f64>()),
                NodeKind::Sample,
            )
        };
        if nodes.iter().all(|q| (q.position - p).norm() > 0.05) {
            nodes.push(Node { position: p, kind });
        }
    }
    let mut pairs = Vec::new();
    for i in 1..n {
        pairs.push(((rng.random::<u64>() % i as u64) as usize, i));
    }
    for _ in 0..(rng.random::<u64>() % (n as u64 + 1)) {
        let a = (rng.random::<u64>() % n as u64) as usize;
        let b = (rng.random::<u64>() % n as u64) as usize;
        if a != b
            && !pairs.contains(&(a.min(b), a.max(b)))
            && !pairs.contains(&(a.max(b), a.min(b)))
        {
            pairs.push((a, b));
        }
    }
    let landmarks = (0..rng.random::<u64>() % 4)
        .map(|_| Point2::new(10.0 * rng.random::<f64>(), 10.0 * rng.random::<f64>()))
        .collect();
    let field = OpenField {
        bounds: (Point2::new(-1.0, -1.0), Point2::new(11.0, 11.0)),
        obstacles: vec![],
        radius: 0.1,
        landmarks,
        range: 3.0 + 3.0 * rng.random::<f64>(),
        regions,
    };
    let roadmap = Roadmap::from_nodes(&field, nodes, 0, &pairs, 0.5, update_at).unwrap();
    let models = Models {
        motion: MotionNoise {
            alpha1: 0.01,
            alpha2: 0.002,
            alpha3: 0.02,
            alpha4: 0.002,
        },
        sensor: SensorNoise {
            sigma_range: 0.15,
            sigma_bearing: 0.08,
        },
    };
    let prepared = Prepared::new(TransferEstimator::new(models).unwrap(), &roadmap).unwrap();
    let belief = Belief::new(
        Vector3::new(5.0, 5.0, 2.0 * rng.random::<f64>() - 1.0),
        Matrix3::from_diagonal(&Vector3::new(0.02, 0.02, 0.005)),
    );
    let eta = [0.3, 0.6, 1.0, f64::INFINITY][(rng.random::<u64>() % 4) as usize];
    Case {
        roadmap,
        prepared,
        query: Query {
            start: 0,
            belief,
            eta,
            targets: None,
            collision_budget: f64::INFINITY,
        },
    }
}

/// Least cost per region over every walk of at most `max_edges` edges, and over simple
/// paths only.
fn brute_force(case: &Case, cost: &impl MotionCost, max_edges: usize) -> (Vec<f64>, Vec<f64>) {
    let regions = case.roadmap.instances.len();
    let mut walks = vec![f64::INFINITY; regions];
    let mut simple = vec![f64::INFINITY; regions];
    let start_pos = case.roadmap.nodes[case.query.start].position;
    let mut stack = vec![(
        case.query.start,
        case.query.belief,
        0.0,
        vec![case.query.start],
    )];
    while let Some((u, b, g, walk)) = stack.pop() {
        let is_simple = {
            let mut seen = walk.clone();
            seen.sort_unstable();
            seen.dedup();
            seen.len() == walk.len()
        };
        for (r, list) in case.roadmap.instances.iter().enumerate() {
            if list.contains(&u) && b.trace() <= case.query.eta {
                let total = g + cost.terminal(&start_pos, &case.roadmap.nodes[u].position, &b);
                walks[r] = walks[r].min(total);
                if is_simple {
                    simple[r] = simple[r].min(total);
                }
            }
        }
        if walk.len() > max_edges {
            continue;
        }
        for &e in &case.roadmap.outgoing[u] {
            let next = case.prepared.propagate(&case.roadmap, &b, e);
            let edge = &case.roadmap.edges[e];
            let mut w = walk.clone();
            w.push(edge.to);
            stack.push((edge.to, next, g + cost.arrival(edge.length(), &next), w));
        }
    }
    (walks, simple)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
}

fn check_case(case: &Case, cost: &impl MotionCost) -> Result<(), String> {
    let (walks, simple) = brute_force(case, cost, WALK_EDGES);
    // The default ε (1e-9): the least-cost feasible walk up to a factor (1 + 1e-9)^(h+1),
    // checked against every walk of up to WALK_EDGES edges. ε = 0 can run into the cap
    // where a target has no walk within η (see DEFAULT_EPSILON); the cap must not be
    // reached here.
    let exact_options = ExactOptions {
        label_cap: 200_000,
        ..ExactOptions::default()
    };
    check_exact(case, cost, &walks, &simple, &exact_options, 1e-7)
}

fn check_exact(
    case: &Case,
    cost: &impl MotionCost,
    walks: &[f64],
    simple: &[f64],
    options: &ExactOptions,
    slack: f64,
) -> Result<(), String> {
    let close = |a: f64, b: f64| (a - b).abs() <= slack * (1.0 + a.abs().max(b.abs()));
    let ex = exact(&case.roadmap, &case.prepared, cost, &case.query, options).unwrap();
    ensure!(!ex.stats.cap_reached, "label cap reached: {:?}", ex.stats);
    let breadth = bfs(&case.roadmap, &case.prepared, cost, &case.query).unwrap();
    for r in 0..walks.len() {
        match &ex.outcomes[r] {
            RegionOutcome::Feasible(a) => {
                let (again, beliefs) = evaluate_walk(
                    &case.roadmap,
                    &case.prepared,
                    cost,
                    &case.query.belief,
                    &a.path,
                )
                .unwrap();
                ensure!(
                    close(again, a.cost),
                    "reported {} re-evaluated {again}",
                    a.cost
                );
                if beliefs.len() != a.beliefs.len() {
                    return Err("belief count".into());
                }
                ensure!(close(a.goal_trace, beliefs[beliefs.len() - 1].trace()));
                ensure!(a.goal_trace <= case.query.eta);
                ensure!(
                    a.cost <= walks[r] + slack * (1.0 + walks[r].abs()),
                    "exact {} above walks {}",
                    a.cost,
                    walks[r]
                );
                ensure!(
                    a.cost <= simple[r] + slack * (1.0 + simple[r].abs()),
                    "exact {} above simple {}",
                    a.cost,
                    simple[r]
                );
                if a.path.len() <= WALK_EDGES + 1 {
                    ensure!(
                        close(a.cost, walks[r]),
                        "region {r}: exact {} brute {}",
                        a.cost,
                        walks[r]
                    );
                }
            }
            _ => ensure!(
                walks[r].is_infinite(),
                "exact found nothing, brute force found {}",
                walks[r]
            ),
        }
        if let RegionOutcome::Feasible(b) = &breadth.outcomes[r] {
            let e = ex.outcomes[r].answer();
            ensure!(e.is_some(), "bfs feasible but exact not");
            ensure!(b.cost >= e.map_or(f64::INFINITY, |a| a.cost) - slack * (1.0 + b.cost.abs()));
            let (again, _) = evaluate_walk(
                &case.roadmap,
                &case.prepared,
                cost,
                &case.query.belief,
                &b.path,
            )
            .unwrap();
            ensure!(close(again, b.cost));
            ensure!(
                b.cost >= simple[r] - 1e-9 * (1.0 + b.cost.abs()),
                "bfs paths are simple"
            );
        }
    }
    Ok(())
}

/// Seeds of the random cases: fixed, so that the suite's run time is too (a random case
/// with an infeasible target can need many labels before the search proves it).
const SEEDS: std::ops::Range<u64> = 0..40;

/// The random case of `seed`, updating at nodes for even seeds and at steps for odd ones.
fn seeded_case(seed: u64) -> Case {
    let update_at = if seed.is_multiple_of(2) {
        UpdateAt::Nodes
    } else {
        UpdateAt::Steps
    };
    random_case(seed, update_at)
}

fn check_all(cost: &impl MotionCost) {
    for seed in SEEDS {
        let case = seeded_case(seed);
        if let Err(e) = check_case(&case, cost) {
            panic!("seed {seed}: {e}");
        }
    }
}

#[test]
fn exact_matches_brute_force_uncertainty() {
    check_all(&Uncertainty);
}

#[test]
fn exact_matches_brute_force_uncertainty_and_distance() {
    check_all(&UncertaintyAndDistance);
}

#[test]
fn exact_matches_brute_force_length() {
    check_all(&PathLength);
    for seed in SEEDS {
        let case = random_case(seed, UpdateAt::Nodes);
        // Dijkstra agrees with the exact search on length when η does not bind; under η it
        // keeps only each node's shortest path and can miss a longer one that arrives
        // feasible, so it is never cheaper than exact.
        let ex = exact(
            &case.roadmap,
            &case.prepared,
            &PathLength,
            &case.query,
            &ExactOptions::default(),
        )
        .unwrap();
        let dj = shortest_length(&case.roadmap, &case.prepared, &case.query).unwrap();
        for (a, b) in ex.outcomes.iter().zip(&dj.outcomes) {
            match (a.answer(), b.answer()) {
                (Some(a), Some(b)) => {
                    assert!(a.cost <= b.cost + 1e-9, "seed {seed}");
                    if case.query.eta.is_infinite() {
                        assert!(
                            close(a.cost, b.cost),
                            "seed {seed}: {} vs {}",
                            a.cost,
                            b.cost
                        );
                    }
                }
                (Some(_), None) => assert!(case.query.eta.is_finite(), "seed {seed}"),
                (None, Some(_)) => panic!("seed {seed}: dijkstra feasible, exact not"),
                (None, None) => {}
            }
        }
    }
}

/// The searches are generic over the estimator: with the step-by-step EKF they give the
/// same answers as with the transfer.
#[test]
fn step_ekf_and_transfer_give_the_same_answers() {
    for seed in 0..10 {
        let case = random_case(seed, UpdateAt::Steps);
        let ekf = Prepared::new(
            StepEkf::new(
                case.prepared.estimator.models,
                tmpnav_ekf::Observations::MaximumLikelihood,
            )
            .unwrap(),
            &case.roadmap,
        )
        .unwrap();
        let a = exact(
            &case.roadmap,
            &case.prepared,
            &Uncertainty,
            &case.query,
            &ExactOptions::default(),
        )
        .unwrap();
        let b = exact(
            &case.roadmap,
            &ekf,
            &Uncertainty,
            &case.query,
            &ExactOptions::default(),
        )
        .unwrap();
        for (x, y) in a.outcomes.iter().zip(&b.outcomes) {
            match (x.answer(), y.answer()) {
                (Some(x), Some(y)) => {
                    assert!(close(x.cost, y.cost), "{} vs {}", x.cost, y.cost);
                }
                (None, None) => {}
                _ => panic!("seed {seed}: one estimator feasible, the other not"),
            }
        }
    }
}

/// The paper's search written out the plain way: a FIFO queue, every node's belief
/// propagated when it is first reached, every instantiation offered in FIFO order. Returns
/// per region (cost, goal, path) of the least-cost feasible instantiation.
fn reference_bfs(
    case: &Case,
    cost: &impl MotionCost,
    belief: &Belief,
) -> Vec<Option<(f64, usize, Vec<usize>)>> {
    let road = &case.roadmap;
    let n = road.nodes.len();
    let mut state: Vec<Option<(Belief, f64, usize)>> = vec![None; n];
    state[case.query.start] = Some((*belief, 0.0, usize::MAX));
    let mut queue = std::collections::VecDeque::from([case.query.start]);
    let mut order = Vec::new();
    while let Some(u) = queue.pop_front() {
        order.push(u);
        let (bu, gu, _) = state[u].unwrap();
        for &e in &road.outgoing[u] {
            let v = road.edges[e].to;
            if state[v].is_none() {
                let bv = case.prepared.propagate(road, &bu, e);
                state[v] = Some((bv, gu + cost.arrival(road.edges[e].length(), &bv), u));
                queue.push_back(v);
            }
        }
    }
    let start_pos = road.nodes[case.query.start].position;
    let mut best: Vec<Option<(f64, usize, Vec<usize>)>> = vec![None; road.instances.len()];
    for &v in &order {
        let (bv, gv, _) = state[v].unwrap();
        for (r, list) in road.instances.iter().enumerate() {
            if !list.contains(&v) || bv.trace() > case.query.eta {
                continue;
            }
            let total = gv + cost.terminal(&start_pos, &road.nodes[v].position, &bv);
            if best[r].as_ref().is_none_or(|(c, _, _)| total < *c) {
                let mut path = vec![v];
                while let Some((_, _, p)) = state[*path.last().unwrap()] {
                    if p == usize::MAX {
                        break;
                    }
                    path.push(p);
                }
                path.reverse();
                best[r] = Some((total, v, path));
            }
        }
    }
    best
}

/// One breadth-first tree serves every belief from its start node: the answers equal the
/// plain search's for each of several start covariances.
#[test]
fn bfs_on_a_shared_tree_equals_the_plain_search() {
    for seed in SEEDS {
        let case = random_case(seed, UpdateAt::Nodes);
        let tree = BfsTree::new(&case.roadmap, case.query.start);
        for scale in [0.0, 0.5, 1.0, 4.0] {
            let belief = Belief::new(case.query.belief.mean, case.query.belief.cov * scale);
            let query = Query {
                belief,
                ..case.query.clone()
            };
            let got =
                bfs_on_tree(&case.roadmap, &case.prepared, &Uncertainty, &tree, &query).unwrap();
            let want = reference_bfs(&case, &Uncertainty, &belief);
            for (r, (g, w)) in got.outcomes.iter().zip(&want).enumerate() {
                match (g.answer(), w) {
                    (Some(a), Some((c, goal, path))) => {
                        assert_eq!(a.cost.to_bits(), c.to_bits(), "seed {seed} region {r}");
                        assert_eq!(a.goal, *goal, "seed {seed} region {r}");
                        assert_eq!(&a.path, path, "seed {seed} region {r}");
                    }
                    (None, None) => {}
                    _ => panic!("seed {seed} region {r}: {g:?} vs {w:?}"),
                }
            }
        }
    }
}

/// The cost floors are lower bounds from any start belief: never above the least walk
/// cost (brute force, η ignored) from the start with Σ = 0, the most demanding start.
#[test]
fn cost_floors_never_exceed_any_walk() {
    fn check(cost: &impl MotionCost) {
        for seed in SEEDS {
            let mut case = random_case(seed, UpdateAt::Nodes);
            case.query.eta = f64::INFINITY;
            let floors = CostFloors::new(&case.roadmap, &case.prepared, cost);
            let given = case.query.belief.cov;
            for scale in [1.0, 0.0] {
                case.query.belief.cov = given * scale;
                let (walks, _) = brute_force(&case, cost, 5);
                let start = case.query.start;
                let from = case.roadmap.nodes[start].position;
                for (r, list) in case.roadmap.instances.iter().enumerate() {
                    let terminal = list
                        .iter()
                        .map(|&g| cost.terminal_lower_bound(&from, &case.roadmap.nodes[g].position))
                        .fold(f64::INFINITY, f64::min);
                    let bound = floors.from_sources(&case.roadmap, &[start], r) + terminal;
                    assert!(
                        bound <= walks[r] + 1e-12,
                        "seed {seed} region {r}: floor {bound} above walk {}",
                        walks[r]
                    );
                }
            }
        }
    }
    check(&Uncertainty);
    check(&UncertaintyAndDistance);
}

/// The history floors (a walk's last edge and length known) are lower bounds too: for every
/// walk of up to 5 edges from the start (start Σ as given and zero), and every prefix of it
/// of at least one edge, the floor after that prefix is at most what the rest of the walk
/// costs, checked by enumeration with the filter alone.
#[test]
fn history_floors_never_exceed_the_rest_of_any_walk() {
    fn check(cost: &impl MotionCost) -> usize {
        let mut checked = 0;
        for seed in SEEDS {
            let mut case = random_case(seed, UpdateAt::Nodes);
            let floors = CostFloors::new(&case.roadmap, &case.prepared, cost).with_history(
                &case.roadmap,
                &case.prepared,
                cost,
                2,
            );
            let given = case.query.belief.cov;
            for scale in [1.0, 0.0] {
                case.query.belief.cov = given * scale;
                let start = case.query.start;
                let from = case.roadmap.nodes[start].position;
                // (node, belief, g, prefixes: (edges, node, arrival edge, g) of the walk).
                let mut stack = vec![(
                    start,
                    case.query.belief,
                    0.0,
                    Vec::<(usize, usize, usize, f64)>::new(),
                )];
                while let Some((u, b, g, prefixes)) = stack.pop() {
                    for (r, list) in case.roadmap.instances.iter().enumerate() {
                        if !list.contains(&u) {
                            continue;
                        }
                        let total = g + cost.terminal(&from, &case.roadmap.nodes[u].position, &b);
                        let terminal_floor =
                            cost.terminal_lower_bound(&from, &case.roadmap.nodes[u].position);
                        // Every prefix but the whole walk: the rest has at least one edge.
                        for &(edges, node, arrival, g_prefix) in
                            &prefixes[..prefixes.len().saturating_sub(1)]
                        {
                            let floor = floors.to_go_after(r, node, arrival, edges);
                            let rest = total - g_prefix - terminal_floor;
                            assert!(
                                floor <= rest + 1e-12 * (1.0 + rest.abs()),
                                "seed {seed} scale {scale} region {r}: floor {floor} after {edges} edges above the rest {rest}"
                            );
                            checked += 1;
                        }
                    }
                    if prefixes.len() >= 5 {
                        continue;
                    }
                    for &e in &case.roadmap.outgoing[u] {
                        let next = case.prepared.propagate(&case.roadmap, &b, e);
                        let edge = &case.roadmap.edges[e];
                        let gv = g + cost.arrival(edge.length(), &next);
                        let mut p = prefixes.clone();
                        p.push((prefixes.len() + 1, edge.to, e, gv));
                        stack.push((edge.to, next, gv, p));
                    }
                }
            }
        }
        checked
    }
    assert!(check(&Uncertainty) > 1000);
    assert!(check(&UncertaintyAndDistance) > 1000);
}

/// The bound the search docs prove for ε > 0: the returned cost is at most `(1 + ε)^(h+1)·C*`,
/// where `C*` is the least cost of a walk of `h` edges whose goal trace is at most
/// `η / (1 + ε)^h` (found here by the search at the default ε = 1e-9 and that tighter η, the
/// default itself being checked against brute force above), and never below that search's
/// optimum at η (the answer is a real walk, re-evaluated here) nor above bfs.
fn check_epsilon(case: &Case, cost: &impl MotionCost, epsilon: f64) -> Result<(), String> {
    let options = |epsilon| ExactOptions {
        epsilon,
        label_cap: 200_000,
    };
    let exact_at = |eta: f64| {
        let query = Query {
            eta,
            ..case.query.clone()
        };
        exact(
            &case.roadmap,
            &case.prepared,
            cost,
            &query,
            &options(tmpnav_prm::DEFAULT_EPSILON),
        )
        .unwrap()
    };
    let optimum = exact_at(case.query.eta);
    let relaxed = exact(
        &case.roadmap,
        &case.prepared,
        cost,
        &case.query,
        &options(epsilon),
    )
    .unwrap();
    ensure!(!optimum.stats.cap_reached && !relaxed.stats.cap_reached);
    let breadth = bfs(&case.roadmap, &case.prepared, cost, &case.query).unwrap();
    // The optimum at the tighter η of each walk length h up to the longest answer.
    let longest = relaxed
        .outcomes
        .iter()
        .filter_map(|o| o.answer().map(|a| a.path.len() - 1))
        .max()
        .unwrap_or(0);
    let tighter: Vec<(f64, tmpnav_prm::SearchResult)> = (1..=longest)
        .map(|h| {
            let factor = (1.0 + epsilon).powi(h as i32);
            (factor, exact_at(case.query.eta / factor))
        })
        .collect();
    for r in 0..relaxed.outcomes.len() {
        let Some(found) = relaxed.outcomes[r].answer() else {
            ensure!(
                optimum.outcomes[r].answer().is_none()
                    || epsilon > 0.0 && breadth.outcomes[r].answer().is_none(),
                "region {r}: ε = {epsilon} found nothing"
            );
            continue;
        };
        let (again, beliefs) = evaluate_walk(
            &case.roadmap,
            &case.prepared,
            cost,
            &case.query.belief,
            &found.path,
        )
        .unwrap();
        ensure!(
            close(again, found.cost),
            "reported {} walked {again}",
            found.cost
        );
        ensure!(beliefs[beliefs.len() - 1].trace() <= case.query.eta);
        let best = optimum.outcomes[r]
            .answer()
            .ok_or(format!("region {r}: ε = {epsilon} feasible, ε = 0 not"))?;
        ensure!(
            found.cost >= best.cost - 1e-7 * (1.0 + best.cost),
            "region {r}: ε = {epsilon} gives {} below the optimum {}",
            found.cost,
            best.cost
        );
        if let Some(b) = breadth.outcomes[r].answer() {
            ensure!(found.cost <= b.cost + 1e-12, "region {r}: above bfs");
        }
        // The bound against the optimum at the tighter η of each walk length h.
        for (h, (factor, tighter)) in tighter.iter().enumerate().map(|(i, t)| (i + 1, t)) {
            // One more factor 1 + ε than the η side: the cheapest search drops a label
            // once (1 + ε) times its lower bound reaches the best cost found.
            let factor = *factor * (1.0 + epsilon);
            if let Some(t) = tighter.outcomes[r].answer()
                && t.path.len() - 1 <= h
            {
                ensure!(
                    found.cost <= factor * t.cost * (1.0 + 1e-7),
                    "region {r}: ε = {epsilon} gives {} above (1+ε)^({h}+1)·{} = {}",
                    found.cost,
                    t.cost,
                    factor * t.cost
                );
            }
        }
    }
    Ok(())
}

#[test]
fn epsilon_stays_within_its_proven_bound() {
    for seed in SEEDS {
        let case = seeded_case(seed);
        // 0.5 is the belief plugins' default.
        for epsilon in [0.05, 0.1, 0.3, 0.5] {
            if let Err(e) = check_epsilon(&case, &Uncertainty, epsilon) {
                panic!("seed {seed}, ε = {epsilon}: {e}");
            }
            if let Err(e) = check_epsilon(&case, &UncertaintyAndDistance, epsilon) {
                panic!("seed {seed}, ε = {epsilon} (distance): {e}");
            }
        }
    }
}

/// Walks longer than this are not enumerated by the Pareto oracle (it compares each with
/// every front walk at its node).
const PARETO_WALK_EDGES: usize = 5;

/// Every walk of at most `max_edges` edges ending at an instantiation of `region` within η
/// and at most `ceiling`: (goal node, whole cost, belief at the goal, edges).
fn feasible_walks(
    case: &Case,
    cost: &impl MotionCost,
    region: usize,
    ceiling: f64,
    max_edges: usize,
) -> Vec<(usize, f64, Belief, usize)> {
    let start_pos = case.roadmap.nodes[case.query.start].position;
    let mut found = Vec::new();
    let mut stack = vec![(case.query.start, case.query.belief, 0.0, 0usize)];
    while let Some((u, b, g, edges)) = stack.pop() {
        if case.roadmap.instances[region].contains(&u) && b.trace() <= case.query.eta {
            let total = g + cost.terminal(&start_pos, &case.roadmap.nodes[u].position, &b);
            if total <= ceiling {
                found.push((u, total, b, edges));
            }
        }
        if edges == max_edges || g > ceiling {
            continue;
        }
        for &e in &case.roadmap.outgoing[u] {
            let next = case.prepared.propagate(&case.roadmap, &b, e);
            let edge = &case.roadmap.edges[e];
            stack.push((
                edge.to,
                next,
                g + cost.arrival(edge.length(), &next),
                edges + 1,
            ));
        }
    }
    found
}

/// Whether ending with belief `a` at `node` is at least as good as ending with `b` for
/// every next edge (checked by propagating both over each outgoing edge) and for stopping,
/// within the factor `scale` (`Σ_a ⪯ scale·Σ_b`, after each edge too).
fn continuation_dominates(case: &Case, node: usize, a: &Belief, b: &Belief, scale: f64) -> bool {
    let le = |x: &Matrix3<f64>, y: &Matrix3<f64>| {
        let d = y * scale - x;
        let d = (d + d.transpose()) * 0.5;
        d.symmetric_eigenvalues().min() >= -1e-9 * (1.0 + x.amax().max(y.amax()))
    };
    le(&a.cov, &b.cov)
        && case.roadmap.outgoing[node].iter().all(|&e| {
            let pa = case.prepared.propagate(&case.roadmap, a, e);
            let pb = case.prepared.propagate(&case.roadmap, b, e);
            le(&pa.cov, &pb.cov)
        })
}

/// Checks the Pareto fronts of every region at `epsilon`, with the ceiling at
/// `ceiling_factor` times the cheapest walk (a ceiling keeps ε = 0 finite on loops).
fn check_pareto(
    case: &Case,
    cost: &impl MotionCost,
    epsilon: f64,
    ceiling_factor: f64,
) -> Result<usize, String> {
    let floors = CostFloors::new(&case.roadmap, &case.prepared, cost)
        .with_turns(&case.roadmap, &case.prepared);
    let options = ExactOptions {
        epsilon,
        label_cap: 5_000,
    };
    let mut checked = 0;
    for region in 0..case.roadmap.instances.len() {
        let query = Query {
            targets: Some(vec![region]),
            ..case.query.clone()
        };
        if std::env::var_os("PARETO_LOG").is_some() {
            eprintln!("eps {epsilon} region {region}: searching");
        }
        // The cheapest walk at the library's default ε (ε = 0 can run for minutes towards
        // a region with no walk within η, see DEFAULT_EPSILON).
        let cheapest = tmpnav_prm::exact_with(
            &case.roadmap,
            &case.prepared,
            cost,
            &floors,
            &query,
            &ExactOptions {
                label_cap: 200_000,
                ..ExactOptions::default()
            },
        )
        .unwrap();
        let Some(best) = cheapest.outcomes[region].answer().map(|a| a.cost) else {
            continue;
        };
        let ceiling = ceiling_factor * best + 0.01;
        if std::env::var_os("PARETO_LOG").is_some() {
            eprintln!("  cheapest {best}, ceiling {ceiling}");
        }
        let result = pareto_with(
            &case.roadmap,
            &case.prepared,
            cost,
            &floors,
            &query,
            &options,
            tmpnav_prm::FrontCeiling::absolute(ceiling),
        )
        .unwrap();
        if std::env::var_os("PARETO_LOG").is_some() {
            eprintln!(
                "eps {epsilon} region {region}: {} labels, front {}, {:?}",
                result.stats.labels,
                result.fronts[region].len(),
                result.stats.elapsed
            );
        }
        if result.stats.cap_reached {
            // ε = 0's fronts can be huge (see the test's docs): such a region is left out,
            // and the test counts how many were checked.
            continue;
        }
        checked += 1;
        let front = &result.fronts[region];
        if epsilon == 0.0 {
            ensure!(
                front.first().is_some_and(|f| f.cost <= best * (1.0 + 1e-6)),
                "region {region}: front starts at {:?}, cheapest {best}",
                front.first().map(|f| f.cost)
            );
        }
        // Every member is a real feasible walk of its stated cost, within the ceiling.
        for f in front {
            let (total, beliefs) = evaluate_walk(
                &case.roadmap,
                &case.prepared,
                cost,
                &case.query.belief,
                &f.path,
            )
            .ok_or("a front walk uses a missing edge")?;
            ensure!(
                close(total, f.cost),
                "front walk costs {total}, says {}",
                f.cost
            );
            let end = beliefs.last().unwrap();
            ensure!(end.trace() <= case.query.eta && f.cost <= ceiling);
            ensure!(*f.path.last().unwrap() == f.goal);
        }
        // Every feasible walk of h edges within the ceiling is dominated by a member at its
        // node within (1 + ε)^h, when that factor keeps it within η and the ceiling.
        let walks = feasible_walks(case, cost, region, ceiling, PARETO_WALK_EDGES);
        if std::env::var_os("PARETO_LOG").is_some() {
            eprintln!("  {} walks", walks.len());
        }
        for (node, total, belief, h) in walks {
            let scale = (1.0 + epsilon).powi(h as i32) * (1.0 + 1e-9);
            if scale * belief.trace() > case.query.eta || scale * total > ceiling {
                continue;
            }
            let covered = front.iter().any(|f| {
                f.goal == node
                    && f.cost <= total * scale + 1e-12
                    && continuation_dominates(case, node, f.beliefs.last().unwrap(), &belief, scale)
            });
            ensure!(
                covered,
                "region {region}: a walk to node {node} of cost {total} (trace {}) is dominated by no front member ({} members)",
                belief.trace(),
                front.len()
            );
        }
    }
    Ok(checked)
}

/// The Pareto search: every walk (up to WALK_EDGES edges) to a region within η and the
/// ceiling is dominated, for every continuation, by a walk of the front at its goal node
/// (at ε = 0 exactly, at ε = 0.1 within its proven factor); every front walk is real and
/// feasible; at ε = 0 the front starts at the cheapest walk. ε = 0 with a ceiling of 1.1
/// times the cheapest walk and a cap of 5,000 labels (a capped region is left out and
/// counted): its fronts grow fast with the ceiling (hundreds of walks at twice the
/// cheapest on ten nodes, and no end within minutes on some), which is why the plugins
/// default to ε > 0 (0.5).
#[test]
fn pareto_fronts_dominate_every_walk() {
    let mut checked = [0usize; 2];
    for seed in SEEDS {
        let case = seeded_case(seed);
        if std::env::var_os("PARETO_LOG").is_some() {
            eprintln!("seed {seed}");
        }
        for (i, result) in [
            check_pareto(&case, &Uncertainty, 0.0, 1.1),
            check_pareto(&case, &UncertaintyAndDistance, 0.0, 1.1),
            check_pareto(&case, &Uncertainty, 0.1, 3.0),
            check_pareto(&case, &UncertaintyAndDistance, 0.1, 3.0),
        ]
        .into_iter()
        .enumerate()
        {
            match result {
                Ok(n) => checked[i / 2] += n,
                Err(e) => panic!("seed {seed}: {e}"),
            }
        }
    }
    // Three regions per case, two costs, 40 seeds: most must have been checked.
    assert!(
        checked[0] >= 150 && checked[1] >= 150,
        "regions checked (ε = 0, ε = 0.1): {checked:?}"
    );
}

/// A region's front as (walk, cost) pairs, in the front's order.
fn front_walks(result: &tmpnav_prm::ParetoResult, region: usize) -> Vec<(Vec<usize>, f64)> {
    result.fronts[region]
        .iter()
        .map(|a| (a.path.clone(), a.cost))
        .collect()
}

/// A relative ceiling κ (the cheapest walk found by the front's own search) gives the front
/// an absolute ceiling of κ times the cheapest walk gives: the same walks in the same
/// order, and the same cheapest answer as the cheapest-walk search, at ε = 0 and ε = 0.1.
#[test]
fn a_relative_front_ceiling_is_the_absolute_one_over_the_cheapest_walk() {
    let mut compared = 0;
    for seed in SEEDS {
        let case = seeded_case(seed);
        let floors = CostFloors::new(&case.roadmap, &case.prepared, &Uncertainty)
            .with_turns(&case.roadmap, &case.prepared);
        for (epsilon, kappa) in [(0.0, 1.1), (0.1, 2.0)] {
            let options = ExactOptions {
                epsilon,
                label_cap: 5_000,
            };
            for region in 0..case.roadmap.instances.len() {
                let query = Query {
                    targets: Some(vec![region]),
                    ..case.query.clone()
                };
                let front = |ceiling| {
                    pareto_with(
                        &case.roadmap,
                        &case.prepared,
                        &Uncertainty,
                        &floors,
                        &query,
                        &options,
                        ceiling,
                    )
                    .unwrap()
                };
                let relative = front(tmpnav_prm::FrontCeiling {
                    relative: kappa,
                    absolute: f64::INFINITY,
                });
                let Some(cheapest) = relative.outcomes[region].answer().map(|a| a.cost) else {
                    continue;
                };
                let absolute = front(tmpnav_prm::FrontCeiling::absolute(kappa * cheapest));
                if relative.stats.cap_reached || absolute.stats.cap_reached {
                    continue;
                }
                let walks = |r: &tmpnav_prm::ParetoResult| front_walks(r, region);
                assert_eq!(
                    walks(&relative),
                    walks(&absolute),
                    "seed {seed}, ε = {epsilon}, region {region}"
                );
                if epsilon == 0.0 {
                    // At ε = 0 the front's cheapest is the cheapest walk's cost.
                    let exact = tmpnav_prm::exact_with(
                        &case.roadmap,
                        &case.prepared,
                        &Uncertainty,
                        &floors,
                        &query,
                        &ExactOptions {
                            epsilon: 0.0,
                            label_cap: 200_000,
                        },
                    )
                    .unwrap();
                    if let Some(e) = exact.outcomes[region].answer()
                        && !exact.stats.cap_reached
                    {
                        assert!(
                            (e.cost - cheapest).abs() <= 1e-9 * (1.0 + e.cost),
                            "seed {seed}, region {region}: front's cheapest {cheapest}, exact {}",
                            e.cost
                        );
                    }
                }
                compared += 1;
            }
        }
    }
    assert!(compared >= 150, "regions compared: {compared}");
}

/// One Pareto search for every region (what the belief plugins run for a task state) gives
/// each region the front that a search for it alone gives, at ε = 0: the same walks, in the
/// same order, and the same cheapest walk.
#[test]
fn a_search_for_every_region_gives_each_the_front_of_its_own_search() {
    let mut compared = 0;
    // A third of the seeds: each costs a search per region in a debug build.
    for seed in 0..14 {
        let case = seeded_case(seed);
        let floors = CostFloors::new(&case.roadmap, &case.prepared, &Uncertainty)
            .with_turns(&case.roadmap, &case.prepared)
            .with_history(&case.roadmap, &case.prepared, &Uncertainty, 1);
        let options = ExactOptions {
            epsilon: 0.0,
            label_cap: 20_000,
        };
        let ceiling = tmpnav_prm::FrontCeiling {
            relative: 1.1,
            absolute: f64::INFINITY,
        };
        let search = |targets: Option<Vec<usize>>| {
            let query = Query {
                targets,
                ..case.query.clone()
            };
            pareto_with(
                &case.roadmap,
                &case.prepared,
                &Uncertainty,
                &floors,
                &query,
                &options,
                ceiling,
            )
            .unwrap()
        };
        let all = search(None);
        if all.stats.cap_reached {
            continue;
        }
        for region in 0..case.roadmap.instances.len() {
            let alone = search(Some(vec![region]));
            if alone.stats.cap_reached {
                continue;
            }
            let walks = |r: &tmpnav_prm::ParetoResult| front_walks(r, region);
            assert_eq!(walks(&all), walks(&alone), "seed {seed}, region {region}");
            assert_eq!(
                all.outcomes[region].answer().map(|a| a.cost),
                alone.outcomes[region].answer().map(|a| a.cost),
                "seed {seed}, region {region}: cheapest"
            );
            compared += 1;
        }
    }
    assert!(compared >= 25, "regions compared: {compared}");
}
