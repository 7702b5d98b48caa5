//! Roadmap construction: counts, determinism, collision freedom, clear errors.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::Point2;
use tmpnav_ekf::UpdateAt;
use tmpnav_prm::{Connection, NodeKind, OpenField, PrmError, Roadmap, RoadmapConfig, Space};

fn field() -> OpenField {
    OpenField {
        bounds: (Point2::new(0.0, 0.0), Point2::new(12.0, 8.0)),
        obstacles: vec![(Point2::new(5.0, 0.0), Point2::new(5.5, 6.0))],
        radius: 0.2,
        landmarks: vec![Point2::new(3.0, 7.0), Point2::new(9.0, 1.0)],
        range: 4.0,
        regions: vec![
            ("a".into(), (Point2::new(1.0, 1.0), Point2::new(2.0, 2.0))),
            ("b".into(), (Point2::new(10.0, 1.0), Point2::new(11.0, 2.5))),
        ],
    }
}

fn config() -> RoadmapConfig {
    RoadmapConfig {
        density: 1.0,
        instantiations: 3,
        connection: Connection::Nearest(8),
        step_length: 0.5,
        update_at: UpdateAt::Nodes,
        seed: 7,
        passage_width: 0.0,
    }
}

#[test]
fn counts_follow_density_and_instantiations() {
    let f = field();
    let roadmap = Roadmap::build(&f, &config(), Point2::new(2.0, 5.0)).unwrap();
    let samples = roadmap
        .nodes
        .iter()
        .filter(|n| n.kind == NodeKind::Sample)
        .count();
    assert_eq!(samples, f.free_area().round() as usize);
    assert_eq!(
        roadmap.instances.iter().map(Vec::len).collect::<Vec<_>>(),
        vec![3, 3]
    );
    for (r, list) in roadmap.instances.iter().enumerate() {
        for &n in list {
            assert!(f.region_contains(r, &roadmap.nodes[n].position));
        }
    }
    assert_eq!(roadmap.nodes[roadmap.start].kind, NodeKind::Start);
    for node in &roadmap.nodes {
        assert!(f.disc_free(&node.position));
    }
    for e in &roadmap.edges {
        assert!(f.path_free(
            &roadmap.nodes[e.from].position,
            &roadmap.nodes[e.to].position
        ));
        // Both directions exist, with the same length and reversed headings.
        let back = roadmap.edge_between(e.to, e.from).unwrap();
        assert_eq!(roadmap.edges[back].length(), e.length());
        assert_eq!(
            e.drive.steps(),
            (e.length() / 0.5 - 1e-9).ceil().max(1.0) as usize
        );
        // Nodes update: observations only at the end node, exactly the visible landmarks.
        let mut seen = Vec::new();
        f.visible_landmarks(&roadmap.nodes[e.to].position, &mut seen);
        assert_eq!(e.drive.observed.last().unwrap(), &seen);
    }
    // The wall between x = 5 and 5.5 (up to y = 6) is never crossed below its top.
    for e in &roadmap.edges {
        let (a, b) = (roadmap.nodes[e.from].position, roadmap.nodes[e.to].position);
        if (a.x < 5.0 && b.x > 5.5) || (b.x < 5.0 && a.x > 5.5) {
            let t = (5.25 - a.x) / (b.x - a.x);
            assert!(a.y + t * (b.y - a.y) > 6.0);
        }
    }
    // Every node has at least one edge (k = 8 and a connected field).
    assert!(roadmap.outgoing.iter().all(|o| !o.is_empty()));
    roadmap.check_reachable().unwrap();
}

#[test]
fn sampling_is_deterministic_per_seed() {
    let f = field();
    let a = Roadmap::build(&f, &config(), Point2::new(2.0, 5.0)).unwrap();
    let b = Roadmap::build(&f, &config(), Point2::new(2.0, 5.0)).unwrap();
    assert_eq!(a.nodes, b.nodes);
    assert_eq!(a.edges, b.edges);
    let c = Roadmap::build(
        &f,
        &RoadmapConfig {
            seed: 8,
            ..config()
        },
        Point2::new(2.0, 5.0),
    )
    .unwrap();
    assert_ne!(a.nodes, c.nodes);
}

#[test]
fn radius_connection_links_exactly_the_close_free_pairs() {
    let f = field();
    let cfg = RoadmapConfig {
        connection: Connection::Radius(1.5),
        ..config()
    };
    let roadmap = Roadmap::build(&f, &cfg, Point2::new(2.0, 5.0)).unwrap();
    for (i, a) in roadmap.nodes.iter().enumerate() {
        for (j, b) in roadmap.nodes.iter().enumerate().skip(i + 1) {
            let expected =
                (a.position - b.position).norm() <= 1.5 && f.path_free(&a.position, &b.position);
            assert_eq!(
                roadmap.edge_between(i, j).is_some(),
                expected,
                "pair {i} {j}"
            );
        }
    }
}

#[test]
fn steps_update_sees_landmarks_along_the_edge() {
    let f = field();
    let cfg = RoadmapConfig {
        update_at: UpdateAt::Steps,
        ..config()
    };
    let roadmap = Roadmap::build(&f, &cfg, Point2::new(2.0, 5.0)).unwrap();
    for e in &roadmap.edges {
        for (i, seen) in e.drive.observed.iter().enumerate() {
            let mut expected = Vec::new();
            f.visible_landmarks(&e.drive.step_position(i), &mut expected);
            assert_eq!(seen, &expected);
        }
    }
}

#[test]
fn enclosed_region_is_reported_unreachable() {
    let mut f = field();
    // A box around region b: walls on all four sides.
    f.obstacles.extend([
        (Point2::new(9.5, 0.3), Point2::new(11.7, 0.5)),
        (Point2::new(9.5, 3.0), Point2::new(11.7, 3.2)),
        (Point2::new(9.3, 0.3), Point2::new(9.5, 3.2)),
        (Point2::new(11.5, 0.3), Point2::new(11.7, 3.2)),
    ]);
    f.regions[1].1 = (Point2::new(10.0, 1.0), Point2::new(11.0, 2.5));
    let err = Roadmap::build(&f, &config(), Point2::new(2.0, 5.0)).unwrap_err();
    assert_eq!(
        err,
        PrmError::Unreachable {
            regions: vec!["b".into()]
        }
    );
    assert!(err.to_string().contains("not reachable from the start"));
}

#[test]
fn bad_inputs_get_clear_errors() {
    let f = field();
    let inside_wall = Roadmap::build(&f, &config(), Point2::new(5.2, 3.0)).unwrap_err();
    assert!(
        inside_wall.to_string().contains("not collision free"),
        "{inside_wall}"
    );
    let mut tiny = field();
    tiny.regions[0].1 = (Point2::new(5.1, 1.0), Point2::new(5.4, 1.2));
    let err = Roadmap::build(&tiny, &config(), Point2::new(2.0, 5.0)).unwrap_err();
    assert!(err.to_string().contains("region `a`"), "{err}");
    let err = Roadmap::build(
        &f,
        &RoadmapConfig {
            connection: Connection::Nearest(0),
            ..config()
        },
        Point2::new(2.0, 5.0),
    )
    .unwrap_err();
    assert!(err.to_string().contains("`k`"), "{err}");
    let err = Roadmap::build(
        &f,
        &RoadmapConfig {
            step_length: 0.0,
            ..config()
        },
        Point2::new(2.0, 5.0),
    )
    .unwrap_err();
    assert!(err.to_string().contains("step_length"), "{err}");
}

fn assert_same_roadmap(a: &Roadmap, b: &Roadmap, what: &str) {
    assert_eq!(a.nodes, b.nodes, "{what}: nodes");
    assert_eq!(a.edges, b.edges, "{what}: edges and their drives");
    assert_eq!(a.outgoing, b.outgoing, "{what}: outgoing lists");
    assert_eq!(a.instances, b.instances, "{what}: instantiations");
    assert_eq!(
        a.free_area.to_bits(),
        b.free_area.to_bits(),
        "{what}: free area"
    );
}

/// Big enough that the connection and drive phases split into several chunks.
fn dense_config(update_at: UpdateAt) -> RoadmapConfig {
    RoadmapConfig {
        density: 12.0,
        instantiations: 4,
        connection: Connection::Nearest(10),
        update_at,
        ..config()
    }
}

#[test]
fn the_roadmap_does_not_depend_on_the_thread_count() {
    let f = field();
    for update_at in [UpdateAt::Nodes, UpdateAt::Steps] {
        let cfg = dense_config(update_at);
        let one = Roadmap::build_with_threads(&f, &cfg, Point2::new(2.0, 5.0), 1).unwrap();
        assert!(
            one.edges.len() > 4 * 512,
            "{} edges: too few to split",
            one.edges.len()
        );
        for threads in [2, 3, 8] {
            let many =
                Roadmap::build_with_threads(&f, &cfg, Point2::new(2.0, 5.0), threads).unwrap();
            assert_same_roadmap(&one, &many, &format!("{update_at:?}, {threads} threads"));
        }
    }
}

#[test]
fn the_office_roadmap_does_not_depend_on_the_thread_count() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/office.json");
    let mut scenario = tmpnav_world::Scenario::load(&path).unwrap();
    scenario.planner.set_density(1.0).unwrap();
    let cfg = tmpnav_prm::scenario::roadmap_config(&scenario);
    let start = tmpnav_prm::scenario::start_position(&scenario);
    let one = Roadmap::build_with_threads(&scenario, &cfg, start, 1).unwrap();
    let two = Roadmap::build_with_threads(&scenario, &cfg, start, 2).unwrap();
    let five = Roadmap::build_with_threads(&scenario, &cfg, start, 5).unwrap();
    assert_same_roadmap(&one, &two, "office, 2 threads");
    assert_same_roadmap(&one, &five, "office, 5 threads");
    // The connection test skips the end-point checks: every edge must still pass the full one.
    for e in &one.edges {
        assert!(
            scenario.planning_path_free(&one.nodes[e.from].position, &one.nodes[e.to].position)
        );
    }
}

#[test]
fn estimator_data_are_prepared_lazily_once_and_as_eagerly() {
    use tmpnav_ekf::{Belief, Estimator, Models, MotionNoise, SensorNoise, TransferEstimator};
    let f = field();
    let roadmap =
        Roadmap::build(&f, &dense_config(UpdateAt::Nodes), Point2::new(2.0, 5.0)).unwrap();
    let models = Models {
        motion: MotionNoise {
            alpha1: 0.002,
            alpha2: 0.0005,
            alpha3: 0.01,
            alpha4: 0.0005,
        },
        sensor: SensorNoise {
            sigma_range: 0.1,
            sigma_bearing: 0.05,
        },
    };
    let estimator = TransferEstimator::new(models).unwrap();
    let lazy = tmpnav_prm::Prepared::new(estimator, &roadmap).unwrap();
    assert_eq!(lazy.len(), roadmap.edges.len());
    assert_eq!(lazy.prepared_count(), 0, "nothing is prepared up front");
    let belief = Belief::new(
        nalgebra::Vector3::new(2.0, 5.0, 0.3),
        nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(0.01, 0.02, 0.003)),
    );
    let first = roadmap.outgoing[roadmap.start][0];
    let drive = &roadmap.edges[first].drive;
    let by_hand = estimator.propagate(&belief, drive, &estimator.prepare(drive).unwrap());
    assert_eq!(lazy.propagate(&roadmap, &belief, first), by_hand);
    assert_eq!(
        lazy.prepared_count(),
        1,
        "one edge asked, one edge prepared"
    );
    assert_eq!(lazy.propagate(&roadmap, &belief, first), by_hand);
    assert_eq!(
        lazy.prepared_count(),
        1,
        "asking again prepares nothing more"
    );

    let serial = tmpnav_prm::Prepared::new(estimator, &roadmap).unwrap();
    serial.prepare_all_with_threads(&roadmap, 1).unwrap();
    lazy.prepare_all_with_threads(&roadmap, 4).unwrap();
    assert_eq!(lazy.prepared_count(), roadmap.edges.len());
    for (id, e) in roadmap.edges.iter().enumerate() {
        let eager = estimator.prepare(&e.drive).unwrap();
        assert_eq!(serial.edge(&roadmap, id).unwrap(), &eager, "edge {id}");
        assert_eq!(lazy.edge(&roadmap, id).unwrap(), &eager, "edge {id}");
    }
}

#[test]
fn from_nodes_reports_the_first_bad_pair_in_order() {
    let f = field();
    let at = |x: f64, y: f64| tmpnav_prm::Node {
        position: Point2::new(x, y),
        kind: NodeKind::Sample,
    };
    let nodes = vec![at(1.0, 1.0), at(1.0, 1.0), at(3.0, 1.0)];
    let build = |pairs: &[(usize, usize)]| {
        Roadmap::from_nodes(&f, nodes.clone(), 0, pairs, 0.5, UpdateAt::Nodes).unwrap_err()
    };
    // Nodes 0 and 1 coincide: their edge has no length.
    let zero_length = build(&[(0, 2), (0, 1), (2, 9)]);
    assert!(
        matches!(
            zero_length,
            PrmError::Estimator(tmpnav_ekf::EkfError::ZeroLengthEdge { .. })
        ),
        "{zero_length}"
    );
    let bad = build(&[(0, 2), (2, 9), (0, 1)]);
    assert_eq!(bad, PrmError::InvalidQuery("bad connection (2, 9)".into()));
    let ok = Roadmap::from_nodes(
        &f,
        nodes.clone(),
        0,
        &[(0, 2), (1, 2)],
        0.5,
        UpdateAt::Nodes,
    )
    .unwrap();
    assert_eq!(ok.edges.len(), 4);
}
