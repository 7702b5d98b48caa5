//! Passage nodes (`tmpnav_prm::sampling`): on the office every door gets a node at its
//! centre (the doors derived here from the scenario's wall list, not by the sampler), each
//! passage centre is free and centred in its gap, edges cross doors only near their
//! centres, and the roadmap is the same for the same seed at any thread count.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use nalgebra::Point2;
use tmpnav_prm::{
    NodeKind, PassageKind, PrmError, Roadmap, RoadmapConfig, Space, sampling, scenario,
};
use tmpnav_world::Scenario;

/// A passage width that takes the office's 2 m doors but not its 4 m corridors.
const WIDTH: f64 = 2.5;

/// The office at `density` with its own `planner.passage_width` (4.5 m: doors and
/// corridors).
fn office(density: f64) -> Scenario {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut office = Scenario::load(&root.join("scenarios/office.json")).unwrap();
    assert_eq!(office.planner.passage_width, 4.5, "the shipped office");
    office.planner.density = density;
    office
}

fn doors_only(density: f64) -> Scenario {
    let mut office = office(density);
    office.planner.passage_width = WIDTH;
    office
}

fn build(s: &Scenario, threads: usize) -> Roadmap {
    Roadmap::build_with_threads(
        s,
        &scenario::roadmap_config(s),
        scenario::start_position(s),
        threads,
    )
    .unwrap()
}

/// A door of the oracle: the gap between two consecutive collinear wall segments.
#[derive(Debug)]
struct Door {
    ends: [Point2<f64>; 2],
}

impl Door {
    fn centre(&self) -> Point2<f64> {
        Point2::from((self.ends[0].coords + self.ends[1].coords) / 2.0)
    }
}

/// The doors of a map of axis-parallel walls: along each wall line, a gap of at most
/// `WIDTH` between the end of one segment and the start of the next (the office's walls
/// are axis-parallel; any other segment is refused so the oracle cannot miss a door).
fn doors(walls: &[[Point2<f64>; 2]]) -> Vec<Door> {
    // (line coordinate, along-line interval, horizontal?)
    let mut lines: Vec<(f64, f64, f64, bool)> = Vec::new();
    for [a, b] in walls {
        if a.y == b.y {
            lines.push((a.y, a.x.min(b.x), a.x.max(b.x), true));
        } else {
            assert_eq!(
                a.x, b.x,
                "an oblique wall {a:?}-{b:?}: the oracle cannot read it"
            );
            lines.push((a.x, a.y.min(b.y), a.y.max(b.y), false));
        }
    }
    lines.sort_by(|p, q| {
        (p.3, p.0, p.1)
            .partial_cmp(&(q.3, q.0, q.1))
            .expect("finite walls")
    });
    let mut out = Vec::new();
    // Along each line, the farthest end so far: a gap starts there.
    let mut reach: Option<(bool, f64, f64)> = None;
    for &(line, start, end, horizontal) in &lines {
        match reach {
            Some((h, l, far)) if h == horizontal && l == line => {
                if start > far && start - far <= WIDTH {
                    let at = |t: f64| {
                        if horizontal {
                            Point2::new(t, line)
                        } else {
                            Point2::new(line, t)
                        }
                    };
                    out.push(Door {
                        ends: [at(far), at(start)],
                    });
                }
                reach = Some((h, l, far.max(end)));
            }
            _ => reach = Some((horizontal, line, end)),
        }
    }
    out
}

#[test]
fn the_oracle_finds_the_ten_office_doors() {
    let s = office(1.0);
    let found = doors(&s.wall_segments());
    let centres: Vec<(f64, f64)> = found.iter().map(|d| (d.centre().x, d.centre().y)).collect();
    // The cubicle doors of scenarios/office.json (c6-c9 south, c1-c5 and l north).
    let expected = [
        (13.0, 6.0),
        (19.0, 6.0),
        (25.0, 6.0),
        (31.0, 6.0),
        (3.0, 19.0),
        (9.0, 19.0),
        (15.0, 19.0),
        (21.0, 19.0),
        (27.0, 19.0),
        (33.0, 19.0),
    ];
    assert_eq!(centres, expected);
}

#[test]
fn every_office_door_has_a_passage_node_at_its_centre() {
    for (s, doors_alone) in [
        (doors_only(0.5), true),
        (doors_only(1.5), true),
        (office(1.5), false),
    ] {
        let roadmap = build(&s, 2);
        let what = format!(
            "d = {}, width {}",
            s.planner.density, s.planner.passage_width
        );
        for door in doors(&s.wall_segments()) {
            let c = door.centre();
            let nearest = roadmap
                .nodes
                .iter()
                .filter(|n| n.kind == NodeKind::Passage)
                .map(|n| (n.position - c).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest <= 0.1,
                "{what}: door at {c:?}: nearest passage node {nearest} m away"
            );
            let passage = roadmap
                .passages
                .iter()
                .find(|p| (p.centre - c).norm() <= 0.1)
                .expect("a passage at the door");
            assert_eq!(passage.kind, PassageKind::Door, "{what}: {c:?}");
        }
        let doors_found = roadmap
            .passages
            .iter()
            .filter(|p| p.kind == PassageKind::Door)
            .count();
        assert_eq!(doors_found, 10, "{what}: {:?}", roadmap.passages);
        if doors_alone {
            // The office's corridors are 4 m wide: no passage but its doors.
            assert_eq!(roadmap.passages.len(), 10, "{what}: {:?}", roadmap.passages);
        } else {
            // With 4.5 m the north and south corridors get axis points (y = 17 and 8).
            let corridor: Vec<_> = roadmap
                .passages
                .iter()
                .filter(|p| p.kind == PassageKind::Corridor)
                .collect();
            assert!(corridor.len() > 10, "{what}: {corridor:?}");
            for axis in [8.0, 17.0] {
                assert!(
                    corridor.iter().any(|p| (p.centre.y - axis).abs() < 1e-6),
                    "{what}: no point of the corridor axis y = {axis}"
                );
            }
        }
    }
}

#[test]
fn passage_centres_are_free_and_centred_in_their_gaps() {
    let s = office(1.0);
    let roadmap = build(&s, 2);
    assert!(!roadmap.passages.is_empty());
    for p in &roadmap.passages {
        let c = p.centre;
        assert!(s.planning_free(&c), "{c:?} not free");
        let [a, b] = p.ends;
        let half = (b - a).norm() / 2.0;
        assert!(((a - c).norm() - half).abs() < 1e-9 && ((b - c).norm() - half).abs() < 1e-9);
        // The world's own distance (parry), not the sampler's: nothing nearer than the
        // gap's ends, and along the gap the clearance falls off on both sides.
        let clearance = s.world.wall_distance(&c);
        assert!(
            (clearance - half).abs() < 1e-6,
            "{c:?}: clearance {clearance}, half gap {half}"
        );
        let across = (b - a) / (2.0 * half);
        for t in [0.05, 0.2, 0.5] {
            for sign in [-1.0, 1.0] {
                let q = c + across * (sign * t);
                assert!(
                    s.world.wall_distance(&q) < clearance - 0.01,
                    "{c:?}: clearance {clearance} not maximal across the gap at {q:?}"
                );
            }
        }
    }
    // Every passage node (centres and door-axis nodes) is free.
    for n in roadmap.nodes.iter().filter(|n| n.kind == NodeKind::Passage) {
        assert!(s.planning_free(&n.position));
    }
}

/// For every edge of `roadmap` that crosses one of `doors` (an independent crossing test:
/// the edge's ends on either side of the door's line or on it, and where it meets the
/// line), how far from the door's centre it crosses and its angle off the door's axis
/// (rad); and the crossings per door.
fn door_crossings(roadmap: &Roadmap, doors: &[Door]) -> (Vec<f64>, Vec<f64>, Vec<usize>) {
    let mut offsets = Vec::new();
    let mut angles = Vec::new();
    let mut per_door = vec![0usize; doors.len()];
    for e in &roadmap.edges {
        let (a, b) = (roadmap.nodes[e.from].position, roadmap.nodes[e.to].position);
        for (i, door) in doors.iter().enumerate() {
            let [p, q] = door.ends;
            let (sa, sb) = if p.y == q.y {
                (a.y - p.y, b.y - p.y)
            } else {
                (a.x - p.x, b.x - p.x)
            };
            if sa * sb > 0.0 || sa == sb {
                continue;
            }
            let x = a + (b - a) * (sa / (sa - sb));
            let inside = if p.y == q.y {
                x.x >= p.x.min(q.x) && x.x <= p.x.max(q.x)
            } else {
                x.y >= p.y.min(q.y) && x.y <= p.y.max(q.y)
            };
            if inside {
                per_door[i] += 1;
                offsets.push((x - door.centre()).norm());
                // The angle to the door's line, from the edge's own components.
                let (along, across) = if p.y == q.y {
                    ((b.x - a.x).abs(), (b.y - a.y).abs())
                } else {
                    ((b.y - a.y).abs(), (b.x - a.x).abs())
                };
                angles.push(along.atan2(across));
            }
        }
    }
    (offsets, angles, per_door)
}

#[test]
fn edges_cross_office_doors_only_near_their_centres_and_straight() {
    let s = office(1.5);
    let doors = doors(&s.wall_segments());
    let (offsets, angles, per_door) = door_crossings(&build(&s, 2), &doors);
    let worst = offsets.iter().copied().fold(0.0, f64::max);
    assert!(
        worst <= 0.1 + 1e-9,
        "an edge crosses a door {worst} m from its centre"
    );
    let steepest = angles.iter().copied().fold(0.0, f64::max);
    assert!(
        steepest <= 30f64.to_radians() + 1e-9,
        "an edge crosses a door {}° off its axis",
        steepest.to_degrees()
    );
    // Every cubicle door is used by some edge (each cubicle is reachable only through it).
    for (door, n) in doors.iter().zip(&per_door) {
        assert!(*n > 0, "no edge through the door at {:?}", door.centre());
    }
    // The uniform sampler's edges graze the jambs: the check above can fail.
    let mut uniform = s.clone();
    uniform.planner.passage_width = 0.0;
    let (offsets, angles, _) = door_crossings(&build(&uniform, 2), &doors);
    assert!(angles.iter().any(|&a| a > 30f64.to_radians()));
    let off_centre = offsets.iter().filter(|&&o| o > 0.1).count();
    assert!(
        off_centre > offsets.len() / 2,
        "{off_centre} of {}",
        offsets.len()
    );
}

#[test]
fn the_same_seed_gives_the_same_roadmap_at_any_thread_count() {
    let s = office(1.0);
    let one = build(&s, 1);
    let two = build(&s, 2);
    let again = build(&s, 2);
    for other in [&two, &again] {
        assert_eq!(one.nodes, other.nodes);
        assert_eq!(one.edges, other.edges);
        assert_eq!(one.passages, other.passages);
    }
    let mut reseeded = s.clone();
    reseeded.planner.seed = 2;
    let reseeded = build(&reseeded, 2);
    assert_ne!(one.nodes, reseeded.nodes);
    // Door centres are found from the geometry: another seed finds the same doors
    // (corridor points lie on the same axes, but where along them depends on the draws).
    let doors = |r: &Roadmap| -> Vec<Point2<f64>> {
        r.passages
            .iter()
            .filter(|p| p.kind == PassageKind::Door)
            .map(|p| p.centre)
            .collect()
    };
    let (mut a, mut b) = (doors(&one), doors(&reseeded));
    let key = |p: &Point2<f64>| (p.x, p.y);
    a.sort_by(|p, q| key(p).partial_cmp(&key(q)).unwrap());
    b.sort_by(|p, q| key(p).partial_cmp(&key(q)).unwrap());
    assert_eq!(a.len(), b.len());
    for (p, q) in a.iter().zip(&b) {
        assert!((p - q).norm() < 1e-6, "{p:?} vs {q:?}");
    }
}

#[test]
fn passages_add_nodes_and_leave_the_uniform_samples_as_they_were() {
    let with = doors_only(1.0);
    let mut without = with.clone();
    without.planner.passage_width = 0.0;
    let (a, b) = (build(&with, 2), build(&without, 2));
    assert!(b.passages.is_empty());
    assert!(b.nodes.iter().all(|n| n.kind != NodeKind::Passage));
    let uniform = b.nodes.len();
    // Uniform samples and instantiations first, from the same stream; passages after.
    assert_eq!(a.nodes[..uniform], b.nodes[..]);
    assert!(
        a.nodes[uniform..]
            .iter()
            .all(|n| n.kind == NodeKind::Passage)
    );
    // A centre and up to two door-axis nodes per door.
    let extra = a.nodes.len() - uniform;
    assert!((10..=30).contains(&extra), "{extra} passage nodes");
}

#[test]
fn a_negative_passage_width_is_refused_naming_it() {
    let s = office(1.0);
    let config = RoadmapConfig {
        passage_width: -1.0,
        ..scenario::roadmap_config(&s)
    };
    let err = Roadmap::build(&s, &config, scenario::start_position(&s)).unwrap_err();
    assert!(
        matches!(
            err,
            PrmError::InvalidParameter {
                name: "passage_width",
                ..
            }
        ),
        "{err}"
    );
    assert!(sampling::passages(&s, 0.0, 1, 1).is_empty());
}

/// Distance from `p` to the segment `a`–`b`.
fn to_segment(p: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    (a + ab * t - p).norm()
}

#[test]
fn shortest_walks_into_every_cubicle_pass_its_door_centre() {
    let s = office(1.0);
    let (walks, worst) = shortest_walks_past_doors(&s);
    assert_eq!(walks, 9 * 5, "nine cubicles, five instantiations each");
    assert!(
        worst <= 0.1,
        "a shortest walk passes {worst} m from its door's centre"
    );
    // On the uniform roadmap they do not: the check can fail.
    let mut uniform = s.clone();
    uniform.planner.passage_width = 0.0;
    let (_, worst) = shortest_walks_past_doors(&uniform);
    assert!(worst > 0.1, "{worst}");
}

/// The number of shortest walks (by length) from the start to every cubicle
/// instantiation, and the farthest any of them passes from its cubicle's door centre.
fn shortest_walks_past_doors(s: &Scenario) -> (usize, f64) {
    let roadmap = build(s, 2);
    // Dijkstra on edge length from the start, written out here (not the crate's search).
    let n = roadmap.nodes.len();
    let (mut dist, mut parent) = (vec![f64::INFINITY; n], vec![usize::MAX; n]);
    let mut done = vec![false; n];
    dist[roadmap.start] = 0.0;
    for _ in 0..n {
        let Some(u) = (0..n)
            .filter(|&i| !done[i] && dist[i].is_finite())
            .min_by(|&i, &j| dist[i].total_cmp(&dist[j]))
        else {
            break;
        };
        done[u] = true;
        for &e in &roadmap.outgoing[u] {
            let edge = &roadmap.edges[e];
            let d = dist[u] + (roadmap.nodes[edge.to].position - roadmap.nodes[u].position).norm();
            if d < dist[edge.to] {
                dist[edge.to] = d;
                parent[edge.to] = u;
            }
        }
    }
    let doors = doors(&s.wall_segments());
    let (mut walks, mut worst) = (0, 0.0_f64);
    for (r, list) in roadmap.instances.iter().enumerate() {
        let region = &s.regions[r];
        if region.kind != tmpnav_world::RegionKind::Cubicle {
            continue;
        }
        // The region's door: the one whose centre is nearest the region's centroid.
        let centroid = region.centroid();
        let door = doors
            .iter()
            .min_by(|a, b| {
                (a.centre() - centroid)
                    .norm()
                    .total_cmp(&(b.centre() - centroid).norm())
            })
            .expect("doors");
        for &goal in list {
            let mut walk = vec![goal];
            while *walk.last().expect("a node") != roadmap.start {
                walk.push(parent[*walk.last().expect("a node")]);
            }
            let nearest = walk
                .windows(2)
                .map(|w| {
                    to_segment(
                        &door.centre(),
                        &roadmap.nodes[w[0]].position,
                        &roadmap.nodes[w[1]].position,
                    )
                })
                .fold(f64::INFINITY, f64::min);
            worst = worst.max(nearest);
            walks += 1;
        }
    }
    (walks, worst)
}
