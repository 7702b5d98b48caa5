//! The collision-risk bound of `tmpnav_prm::risk` against Monte Carlo: positions drawn from
//! each step's Gaussian and checked with the world's own disc test (parry and the wall
//! grid of `crates/world`, no code shared with the bound), on office edges near walls and
//! doors. The bound must not fall below the sampled rate (beyond sampling error), must not
//! be absurdly loose, and must grow with the start covariance.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::{Matrix2, Matrix3, Point2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;
use tmpnav_ekf::Belief;
use tmpnav_prm::{RiskModel, Roadmap, scenario};
use tmpnav_world::Scenario;

fn office() -> (Scenario, Roadmap, Arc<RiskModel>) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/office.json");
    let mut sc = Scenario::load(&path).unwrap();
    sc.planner.set_density(0.5).unwrap();
    let roadmap = scenario::roadmap(&sc).unwrap();
    let risk = Arc::new(scenario::risk_model(&sc, &roadmap));
    (sc, roadmap, risk)
}

/// A draw from N(0, cov) by the Cholesky factor and Box–Muller.
fn gaussian(rng: &mut ChaCha8Rng, cov: &Matrix2<f64>) -> Point2<f64> {
    let l = cov.cholesky().map(|c| c.l()).unwrap_or_else(Matrix2::zeros);
    let mut normal = || {
        let u1 = 1.0 - rng.random::<f64>();
        let u2 = rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    };
    let z = nalgebra::Vector2::new(normal(), normal());
    Point2::from(l * z)
}

fn start_on(roadmap: &Roadmap, edge: usize, cov: Matrix3<f64>) -> Belief {
    let d = &roadmap.edges[edge].drive;
    Belief::new(Vector3::new(d.from.x, d.from.y, d.heading), cov)
}

#[test]
fn bound_is_above_the_sampled_collision_rate_and_not_absurdly_loose() {
    let (sc, roadmap, risk) = office();
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let cov = Matrix3::from_diagonal(&Vector3::new(0.03, 0.03, 0.005));
    let samples = 2000;
    let (mut checked, mut bound_sum, mut rate_sum) = (0, 0.0, 0.0);
    for edge in (0..roadmap.edges.len()).step_by(7) {
        let belief = start_on(&roadmap, edge, cov);
        for (p, cov_xy, bound) in risk.edge_steps(&roadmap, &belief, edge) {
            if !(1e-3..0.5).contains(&bound) {
                continue;
            }
            let hits = (0..samples)
                .filter(|_| !sc.robot_free(&(p + gaussian(&mut rng, &cov_xy).coords)))
                .count();
            let rate = hits as f64 / samples as f64;
            // Three standard errors of the sampled rate, and a little for the tail's
            // approximation.
            let slack = 3.0 * (rate.max(bound) * (1.0 - rate) / samples as f64).sqrt() + 1e-3;
            assert!(
                rate <= bound + slack,
                "edge {edge} at ({:.2}, {:.2}): sampled {rate} > bound {bound}",
                p.x,
                p.y
            );
            checked += 1;
            bound_sum += bound;
            rate_sum += rate;
        }
        if checked >= 150 {
            break;
        }
    }
    assert!(checked >= 50, "only {checked} steps near walls");
    // Loose where two segments of one corner both count, or a wall's end is seen along
    // its normal; over many steps, within a small factor of the truth.
    let ratio = bound_sum / rate_sum;
    assert!(
        (1.0..4.0).contains(&ratio),
        "bound / sampled rate over {checked} steps = {ratio:.3}"
    );
}

#[test]
fn edge_risk_grows_with_the_start_covariance_and_sums_its_steps() {
    let (_, roadmap, risk) = office();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut grew = 0;
    for edge in (0..roadmap.edges.len()).step_by(13).take(300) {
        let a = Matrix3::from_fn(|_, _| rng.random::<f64>() - 0.5);
        let small = a * a.transpose() * 0.05;
        let e = Matrix3::from_fn(|_, _| rng.random::<f64>() - 0.5);
        let large = small + e * e.transpose() * 0.05;
        let r_small = risk.edge_risk(&roadmap, &start_on(&roadmap, edge, small), edge);
        let r_large = risk.edge_risk(&roadmap, &start_on(&roadmap, edge, large), edge);
        assert!(
            r_small <= r_large * (1.0 + 1e-9) + 1e-15,
            "edge {edge}: {r_small} > {r_large}"
        );
        if r_large > r_small * 1.01 {
            grew += 1;
        }
        let steps: f64 = risk
            .edge_steps(&roadmap, &start_on(&roadmap, edge, small), edge)
            .iter()
            .map(|s| s.2)
            .sum();
        assert!((steps - r_small).abs() <= 1e-12 * (1.0 + r_small));
    }
    assert!(grew > 30, "the risk grew on only {grew} edges");
}

/// The searches keep the budget: every answer's risk is within it and is the sum of its
/// walk's edge risks recomputed from its own beliefs; a budget below an unconstrained
/// answer's risk changes that answer or refuses the region as too risky.
#[test]
fn searches_keep_the_collision_budget() {
    use tmpnav_prm::{ExactOptions, Prepared, Query, RegionOutcome, Uncertainty, bfs, exact};
    let (sc, roadmap, risk) = office();
    let models = scenario::models(&sc);
    let prepared = Prepared::new(
        tmpnav_ekf::TransferEstimator::new(models).unwrap(),
        &roadmap,
    )
    .unwrap()
    .with_risk(Arc::clone(&risk));
    let free = Query {
        start: roadmap.start,
        belief: scenario::start_belief(&sc),
        eta: sc.planner.eta,
        targets: None,
        collision_budget: 1e9,
    };
    let options = ExactOptions {
        epsilon: 0.1,
        label_cap: 100_000,
    };
    // Only the regions the paper's search reaches within η: one with no such walk has no
    // cost ceiling, and its exact search alone takes minutes on the office.
    let reached = bfs(&roadmap, &prepared, &Uncertainty, &free).unwrap();
    let free = Query {
        targets: Some(
            (0..reached.outcomes.len())
                .filter(|&r| reached.outcomes[r].answer().is_some())
                .collect(),
        ),
        ..free
    };
    let unconstrained = exact(&roadmap, &prepared, &Uncertainty, &free, &options).unwrap();
    let riskiest = unconstrained
        .outcomes
        .iter()
        .filter_map(RegionOutcome::answer)
        .map(|a| a.risk)
        .fold(0.0, f64::max);
    assert!(
        riskiest > 1e-3,
        "no answer has a risk to constrain ({riskiest})"
    );
    let budget = riskiest / 2.0;
    let query = Query {
        collision_budget: budget,
        ..free.clone()
    };
    let constrained = exact(&roadmap, &prepared, &Uncertainty, &query, &options).unwrap();
    for result in [
        &constrained,
        &bfs(&roadmap, &prepared, &Uncertainty, &query).unwrap(),
    ] {
        for (r, outcome) in result.outcomes.iter().enumerate() {
            let Some(a) = outcome.answer() else { continue };
            assert!(a.risk <= budget, "region {r}: risk {} > {budget}", a.risk);
            let recomputed: f64 = a
                .path
                .windows(2)
                .zip(&a.beliefs)
                .map(|(pair, b)| {
                    let e = roadmap.edge_between(pair[0], pair[1]).unwrap();
                    risk.edge_risk(&roadmap, b, e)
                })
                .sum();
            assert!(
                (recomputed - a.risk).abs() <= 1e-9 * (1.0 + a.risk),
                "region {r}: {recomputed} vs {}",
                a.risk
            );
        }
    }
    for (r, outcome) in unconstrained.outcomes.iter().enumerate() {
        let Some(a) = outcome.answer() else { continue };
        if a.risk > budget {
            match &constrained.outcomes[r] {
                // Another walk (the costs need not compare: with a positive tolerance
                // neither search is exactly optimal).
                RegionOutcome::Feasible(b) => assert!(b.path != a.path, "region {r}"),
                RegionOutcome::TooRisky { least_risk } => assert!(*least_risk > budget),
                other => panic!("region {r}: {other:?}"),
            }
        }
    }
}

/// A random covariance: `A·Aᵀ` scaled per axis (m², m², rad²), often nearly singular.
fn random_cov(rng: &mut ChaCha8Rng, scale: f64) -> Matrix3<f64> {
    let a = Matrix3::from_fn(|_, _| rng.random::<f64>() - 0.5);
    let s = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.3 * rng.random::<f64>()));
    let m = s * a * a.transpose() * s * scale;
    (m + m.transpose()) * 0.5
}

/// The table bound the exact search settles budgets with is never below the risk, over
/// every office edge from random beliefs of every size and heading (arrivals that turn
/// and that do not); and the value `risk_bounded` computes on demand is `risk`'s, bit for
/// bit (the search's answers depend on it).
#[test]
fn table_bound_is_never_below_the_risk_and_the_lazy_value_is_the_risk() {
    let (sc, roadmap, risk) = office();
    let prepared = tmpnav_prm::Prepared::new(
        tmpnav_ekf::TransferEstimator::new(scenario::models(&sc)).unwrap(),
        &roadmap,
    )
    .unwrap()
    .with_risk(Arc::clone(&risk));
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let (mut bounded, mut tight) = (0usize, 0usize);
    for edge in 0..roadmap.edges.len() {
        let d = &roadmap.edges[edge].drive;
        for _ in 0..4 {
            let scale = 10f64.powf(rng.random::<f64>() * 5.0 - 4.0);
            let heading = if rng.random::<bool>() {
                d.heading
            } else {
                (rng.random::<f64>() - 0.5) * std::f64::consts::TAU
            };
            let belief = Belief::new(
                Vector3::new(d.from.x, d.from.y, heading),
                random_cov(&mut rng, scale),
            );
            let value = prepared.risk(&roadmap, &belief, edge);
            // Half the time the first bound is refused, so that both are checked.
            let refuse = rng.random::<bool>();
            let lazy = prepared.risk_bounded(&roadmap, &belief, edge, |_| !refuse);
            assert_eq!(
                lazy.exact().to_bits(),
                value.to_bits(),
                "edge {edge}: lazy {} != {value}",
                lazy.exact()
            );
            assert!(
                lazy.bound >= value,
                "edge {edge}, cov {}: bound {} < risk {value}",
                belief.cov,
                lazy.bound
            );
            let turned = risk.turned(&roadmap, &belief, edge).unwrap();
            if let Some(b) = risk.edge_risk_bound(&roadmap, &turned, edge, |_| !refuse) {
                bounded += 1;
                assert_eq!(b.to_bits(), lazy.bound.to_bits());
                tight += usize::from(b <= 10.0 * value.max(1e-6));
            }
        }
    }
    // The table covers these beliefs and is mostly within a factor 10 (it is worth
    // looking up).
    let total = 4 * roadmap.edges.len();
    assert!(bounded * 10 >= total * 9, "{bounded} of {total} bounded");
    assert!(tight * 2 >= bounded, "{tight} of {bounded} within 10x");
}

/// `planner.risk_inflation = κ` prices every step as the covariance `κ·Σ_xy` there: never
/// below the model at 1 and growing with κ, the steps still report the filter's own
/// covariance and sum to the edge's inflated risk, and the table bound the exact search
/// settles budgets with stays above the inflated risk.
#[test]
fn inflated_risk_reads_scaled_covariances_and_keeps_its_table_bound() {
    let (sc, roadmap, plain) = office();
    let mut inflated_sc = sc.clone();
    inflated_sc.planner.risk_inflation = 2.0;
    let inflated = scenario::risk_model(&inflated_sc, &roadmap);
    let mut more_sc = sc.clone();
    more_sc.planner.risk_inflation = 4.0;
    let more = scenario::risk_model(&more_sc, &roadmap);
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut grew = 0usize;
    for edge in (0..roadmap.edges.len()).step_by(3) {
        let belief = start_on(&roadmap, edge, random_cov(&mut rng, 0.02));
        let (at1, at2, at4) = (
            plain.edge_risk(&roadmap, &belief, edge),
            inflated.edge_risk(&roadmap, &belief, edge),
            more.edge_risk(&roadmap, &belief, edge),
        );
        assert!(at1 <= at2 && at2 <= at4, "edge {edge}: {at1} {at2} {at4}");
        grew += usize::from(at2 > at1 * (1.0 + 1e-9));
        // The steps report the filter's own covariance, and their bounds sum to the
        // edge's risk at the model's inflation.
        let steps = inflated.edge_steps(&roadmap, &belief, edge);
        let plain_steps = plain.edge_steps(&roadmap, &belief, edge);
        assert_eq!(steps.len(), plain_steps.len());
        for ((_, cov, _), (_, plain_cov, _)) in steps.iter().zip(&plain_steps) {
            assert_eq!(cov, plain_cov, "edge {edge}: reported covariances differ");
        }
        let sum: f64 = steps.iter().map(|s| s.2).sum();
        assert!(
            (sum - at2).abs() <= 1e-12 * at2.max(1e-12),
            "edge {edge}: steps {sum} != edge {at2}"
        );
        let turned = inflated.turned(&roadmap, &belief, edge).unwrap();
        if let Some(b) = inflated.edge_risk_bound(&roadmap, &turned, edge, |_| true) {
            assert!(b >= at2, "edge {edge}: table {b} < inflated risk {at2}");
        }
    }
    assert!(grew >= 20, "inflation raised the risk on only {grew} edges");
}
