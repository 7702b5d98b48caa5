//! Execution on hand-built scenarios: a straight corridor with landmarks and a cubicle with
//! a door. Oracles: the plan itself (noise-free runs), the step-by-step EKF of tmpnav-ekf
//! (noise-free covariances), the chi-square interval (consistency), and re-execution
//! (determinism).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::{Matrix3, Point2, Vector3};
use std::path::Path;
use tmpnav_ekf::{
    Belief, EdgeDrive, Estimator, LandmarkVisibility, Observations, StepEkf, UpdateAt,
};
use tmpnav_sim::{
    Leg, Mission, MonteCarlo, PlannedNode, SimOptions, Simulator, TrueNoise, scenario_models,
    stats::nees_interval_95,
};
use tmpnav_world::Scenario;

/// A 30 m × 3 m corridor between walls at y = 0.5 and y = 3.5, landmarks every 4 m on
/// both sides, a start region at its west end and a goal region near its east end.
fn corridor(update_at: &str) -> Scenario {
    let landmarks: Vec<String> = (0..7)
        .flat_map(|i| {
            let x = 3.0 + 4.0 * f64::from(i);
            [
                format!(r#"{{"id": {}, "position": [{x}, 0.55]}}"#, 2 * i),
                format!(r#"{{"id": {}, "position": [{x}, 5.45]}}"#, 2 * i + 1),
            ]
        })
        .collect();
    let text = format!(
        r#"{{
        "bounds": {{"min": [0, 0], "max": [30, 6]}},
        "walls": [[[0, 0.5], [30, 0.5]], [[0, 5.5], [30, 5.5]]],
        "regions": [
            {{"name": "s", "kind": "start", "polygon": [[0.5, 2.5], [1.5, 2.5], [1.5, 3.5], [0.5, 3.5]]}},
            {{"name": "g", "kind": "goal", "polygon": [[24, 2], [28, 2], [28, 4], [24, 4]]}},
            {{"name": "mid", "kind": "goal", "polygon": [[12, 2], [14, 2], [14, 4], [12, 4]]}}
        ],
        "landmarks": [{}],
        "start": {{"mean": [1, 3, 0.2]}},
        "planner": {{"update_at": "{update_at}"}}
    }}"#,
        landmarks.join(",")
    );
    Scenario::from_json_str(&text, Path::new("."), "corridor").unwrap()
}

fn start_belief(scenario: &Scenario) -> Belief {
    Belief::new(scenario.start.mean, scenario.start.covariance)
}

/// Two legs: to the middle region with a kink, then straight on to the goal.
fn corridor_mission(scenario: &Scenario) -> Mission {
    Mission {
        start: start_belief(scenario),
        legs: vec![
            Leg {
                action: "(goto_region s mid)".into(),
                goal_region: "mid".into(),
                nodes: vec![
                    PlannedNode::at(1.0, 3.0),
                    PlannedNode::at(6.0, 3.6),
                    PlannedNode::at(13.0, 3.0),
                ],
            },
            Leg {
                action: "(goto_region mid g)".into(),
                goal_region: "g".into(),
                nodes: vec![
                    PlannedNode::at(13.0, 3.0),
                    PlannedNode::at(19.5, 3.0),
                    PlannedNode::at(26.0, 3.0),
                ],
            },
        ],
    }
}

struct ScenarioVisibility<'a>(&'a Scenario);

impl LandmarkVisibility for ScenarioVisibility<'_> {
    fn visible_from(&self, position: &Point2<f64>, out: &mut Vec<Point2<f64>>) {
        out.extend(
            self.0
                .landmarks
                .iter()
                .filter(|l| self.0.landmark_visible(position, l))
                .map(|l| l.position),
        );
    }
}

fn close(a: &Matrix3<f64>, b: &Matrix3<f64>) -> bool {
    (a - b).abs().max() <= 1e-9 * (1.0 + b.abs().max())
}

#[test]
fn noise_free_run_follows_the_plan_and_the_planned_covariances() {
    for update_at in ["nodes", "steps"] {
        let scenario = corridor(update_at);
        let mission = corridor_mission(&scenario);
        let mut options = SimOptions::from_scenario(&scenario);
        options.noise = TrueNoise::NONE;
        let sim = Simulator::new(&scenario, mission.clone(), options).unwrap();
        let record = sim.run(42, 0);
        assert!(record.success && !record.collided, "{update_at}");
        assert!(record.legs.iter().all(|l| l.reached));
        assert!(record.final_error < 1e-9, "{}", record.final_error);

        // The oracle: the planner's own step-by-step EKF with maximum-likelihood readings
        // along the same edges.
        let ekf =
            StepEkf::new(scenario_models(&scenario), Observations::MaximumLikelihood).unwrap();
        let policy = if update_at == "nodes" {
            UpdateAt::Nodes
        } else {
            UpdateAt::Steps
        };
        let mut belief = mission.start;
        let mut expected = Vec::new();
        for leg in &mission.legs {
            for pair in leg.nodes.windows(2) {
                let drive = EdgeDrive::new(
                    pair[0].position,
                    pair[1].position,
                    scenario.planner.step_length,
                    policy,
                    &ScenarioVisibility(&scenario),
                    0,
                )
                .unwrap();
                belief = ekf.propagate(&belief, &drive, &());
                expected.push(belief);
            }
        }
        assert_eq!(record.nodes.len(), expected.len());
        for (node, want) in record.nodes.iter().zip(&expected) {
            let truth = Vector3::from(node.truth);
            let estimate = Vector3::from(node.estimate);
            assert!(
                (truth - want.mean).abs().max() < 1e-9,
                "{truth} vs {}",
                want.mean
            );
            assert!((estimate - truth).abs().max() < 1e-9);
            let cov = Matrix3::from_fn(|i, j| node.covariance[i][j]);
            assert!(close(&cov, &want.cov), "{update_at}: {cov} vs {}", want.cov);
            assert!(node.nees.unwrap() < 1e-12);
        }
        // The trace: start, the turn at the start and one point per step.
        let steps: usize = [5.036, 7.026, 6.5, 6.5]
            .iter()
            .map(|l: &f64| (l / 0.5).ceil() as usize)
            .sum();
        assert_eq!(record.trace.len(), 1 + 3 + steps, "{update_at}");
    }
}

#[test]
fn filter_is_consistent_over_500_runs() {
    let scenario = corridor("nodes");
    let mission = Mission {
        start: start_belief(&scenario),
        legs: vec![Leg {
            action: "(goto_region s g)".into(),
            goal_region: "g".into(),
            nodes: (0..6)
                .map(|i| PlannedNode::at(1.0 + 5.0 * f64::from(i), 3.0))
                .collect(),
        }],
    };
    let sim = Simulator::new(&scenario, mission, SimOptions::from_scenario(&scenario)).unwrap();
    let report = MonteCarlo {
        runs: 500,
        seed: 2026,
        threads: None,
    }
    .execute(&sim)
    .unwrap();
    let (lo, hi) = nees_interval_95(500);
    let by_node = &report.summary.nees_mean_by_node;
    assert_eq!(by_node.len(), 5);
    eprintln!("NEES by node {by_node:?}, interval [{lo}, {hi}]");
    // Each node's mean over the 500 runs is one chi-square test (the interval is exact for
    // independent runs); the nodes are checked one by one, the final node included.
    for (i, &mean) in by_node.iter().enumerate() {
        assert!(
            lo <= mean && mean <= hi,
            "node {i}: mean NEES {mean} outside [{lo}, {hi}]"
        );
    }
    let overall = report.summary.nees_mean;
    assert!(
        lo <= overall && overall <= hi,
        "mean NEES {overall} outside [{lo}, {hi}]"
    );
    // The noise is real: the estimate is wrong by centimetres, not by zero.
    assert!(report.summary.final_estimation_error_mean > 1e-3);
    assert_eq!(report.summary.collision_rate, 0.0);
    assert_eq!(report.summary.success_rate, 1.0);
}

#[test]
fn same_seed_same_records_at_any_thread_count() {
    let scenario = corridor("steps");
    let sim = Simulator::new(
        &scenario,
        corridor_mission(&scenario),
        SimOptions::from_scenario(&scenario),
    )
    .unwrap();
    let at = |threads, seed| {
        MonteCarlo {
            runs: 40,
            seed,
            threads: Some(threads),
        }
        .execute(&sim)
        .unwrap()
    };
    let one = at(1, 9);
    assert_eq!(one, at(2, 9));
    assert_eq!(one, at(3, 9));
    // A run is a function of (seed, index) alone.
    assert_eq!(one.records[17], sim.run(9, 17));
    assert_ne!(one.records, at(2, 10).records);
}

#[test]
fn each_leg_ends_with_the_estimate_on_its_goal_node() {
    let scenario = corridor("nodes");
    let mission = corridor_mission(&scenario);
    let ends: Vec<Point2<f64>> = mission
        .legs
        .iter()
        .map(|l| l.nodes.last().unwrap().position)
        .collect();
    let run = |tolerance: f64| {
        let mut options = SimOptions::from_scenario(&scenario);
        options.controller.arrival_tolerance = tolerance;
        let sim = Simulator::new(&scenario, mission.clone(), options).unwrap();
        MonteCarlo {
            runs: 100,
            seed: 5,
            threads: None,
        }
        .execute(&sim)
        .unwrap()
    };
    let offset = |report: &tmpnav_sim::Report, tolerance: f64| {
        let mut beyond = 0;
        for record in &report.records {
            assert!(
                !record.collided,
                "run {} tol {tolerance}: {:?} nodes {:?} trace {:?}",
                record.run, record.collision, record.nodes, record.trace
            );
            for (leg, end) in record.legs.iter().zip(&ends) {
                let estimate = Point2::new(leg.estimate[0], leg.estimate[1]);
                // With updates at nodes nothing moves the estimate after the drive back,
                // and the last step of the drive lands the estimate on the node.
                let d = (estimate - end).norm();
                assert!(d <= tolerance + 1e-9, "{d} m from the goal node");
                beyond += usize::from(d > 0.05);
            }
        }
        beyond
    };
    let reacquired = run(tmpnav_sim::DEFAULT_ARRIVAL_TOLERANCE);
    assert_eq!(
        offset(&reacquired, tmpnav_sim::DEFAULT_ARRIVAL_TOLERANCE),
        0
    );
    // Without re-acquiring, the update at the goal node leaves the estimate off it.
    let left = run(f64::INFINITY);
    assert!(offset(&left, f64::INFINITY) > 50);
    // The node records (taken right after each update) are the same either way up to the
    // first goal node; the drive back changes only what follows it.
    for (a, b) in reacquired.records.iter().zip(&left.records) {
        assert_eq!(a.nodes[..2], b.nodes[..2]);
    }
}
