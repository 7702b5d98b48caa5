//! Many runs of a mission in parallel, and what they add up to.

use rayon::prelude::*;
use serde::Serialize;

use crate::{
    SimError,
    run::{RunRecord, Simulator},
    stats::{mean, nees_interval_95, percentile},
};

/// How many runs, under which master seed, on how many threads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MonteCarlo {
    /// Number of runs.
    pub runs: usize,
    /// Master seed; run i uses stream i of it.
    pub seed: u64,
    /// Worker threads; `None` for rayon's default (one per core). The results do not
    /// depend on it.
    pub threads: Option<usize>,
}

/// How often one goal region was reached.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegionRate {
    /// Index of the leg.
    pub leg: usize,
    /// The goal region.
    pub region: String,
    /// Fraction of runs that reached it.
    pub reached_rate: f64,
    /// Fraction of runs still on plan after this leg: every goal region up to and
    /// including this one reached, and no collision so far (the measured counterpart of
    /// the prediction's product of per-action probabilities up to this action).
    pub on_plan_rate: f64,
    /// Fraction of runs whose first collision happened during this leg (where the runs
    /// that fail are lost, as opposed to missing the goal region without a collision).
    pub collision_rate: f64,
    /// Fraction of runs that entered it through its door, for cubicle legs.
    pub door_rate: Option<f64>,
}

/// The aggregate of a set of runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Number of runs.
    pub runs: usize,
    /// The master seed.
    pub seed: u64,
    /// Fraction of runs that reached every goal region without collision.
    pub success_rate: f64,
    /// Fraction of runs in which the true disc touched a wall.
    pub collision_rate: f64,
    /// Fraction of cubicle entries (over all runs and cubicle legs) made through the door;
    /// `null` when the mission enters no cubicle.
    pub door_rate: Option<f64>,
    /// Mean distance from the final true position to the plan's final node (m).
    pub final_error_mean: f64,
    /// 95th percentile (nearest rank) of that distance (m).
    pub final_error_p95: f64,
    /// Mean distance from the final true position to the final estimate (m).
    pub final_estimation_error_mean: f64,
    /// Mean NEES over every node of every run (3 for a consistent filter).
    pub nees_mean: f64,
    /// The 95% acceptance interval of the mean NEES *at one node* over this many runs,
    /// `[χ²₀.₀₂₅(3N)/N, χ²₀.₉₇₅(3N)/N]`: the yardstick for [`Summary::nees_mean_by_node`].
    pub nees_interval_95: [f64; 2],
    /// Mean NEES over the runs at each node of the plan (runs stopped by a collision
    /// contribute to the nodes they reached).
    pub nees_mean_by_node: Vec<f64>,
    /// Per goal region, in leg order.
    pub regions: Vec<RegionRate>,
}

/// A summary and the records it was made from (the JSON of `tmpnav simulate`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The aggregate.
    #[serde(flatten)]
    pub summary: Summary,
    /// One record per run, in run order.
    pub records: Vec<RunRecord>,
}

fn rate(count: usize, total: usize) -> f64 {
    if total == 0 {
        f64::NAN
    } else {
        count as f64 / total as f64
    }
}

impl Summary {
    /// Aggregates `records` (all from the same mission).
    pub fn of(records: &[RunRecord], seed: u64) -> Self {
        let n = records.len();
        let finals: Vec<f64> = records.iter().map(|r| r.final_error).collect();
        let estimation: Vec<f64> = records.iter().map(|r| r.final_estimation_error).collect();
        let all_nees: Vec<f64> = records.iter().flat_map(RunRecord::nees_values).collect();
        let node_count = records.iter().map(|r| r.nodes.len()).max().unwrap_or(0);
        let nees_mean_by_node = (0..node_count)
            .map(|i| {
                let at: Vec<f64> = records
                    .iter()
                    .filter_map(|r| r.nodes.get(i).and_then(|node| node.nees))
                    .collect();
                mean(&at)
            })
            .collect();
        let leg_count = records.first().map_or(0, |r| r.legs.len());
        let regions = (0..leg_count)
            .map(|leg| {
                let reached = records.iter().filter(|r| r.legs[leg].reached).count();
                let on_plan = records
                    .iter()
                    .filter(|r| {
                        r.legs[..=leg].iter().all(|l| l.reached)
                            && r.collision.as_ref().is_none_or(|c| c.leg > leg)
                    })
                    .count();
                let collided = records
                    .iter()
                    .filter(|r| r.collision.as_ref().is_some_and(|c| c.leg == leg))
                    .count();
                let entries: Vec<bool> = records
                    .iter()
                    .filter_map(|r| r.legs[leg].entered_through_door)
                    .collect();
                RegionRate {
                    leg,
                    region: records
                        .first()
                        .map(|r| r.legs[leg].region.clone())
                        .unwrap_or_default(),
                    reached_rate: rate(reached, n),
                    on_plan_rate: rate(on_plan, n),
                    collision_rate: rate(collided, n),
                    door_rate: (!entries.is_empty())
                        .then(|| rate(entries.iter().filter(|&&d| d).count(), entries.len())),
                }
            })
            .collect();
        let doors: Vec<bool> = records
            .iter()
            .flat_map(|r| r.legs.iter().filter_map(|l| l.entered_through_door))
            .collect();
        let (lo, hi) = nees_interval_95(n);
        Summary {
            runs: n,
            seed,
            success_rate: rate(records.iter().filter(|r| r.success).count(), n),
            collision_rate: rate(records.iter().filter(|r| r.collided).count(), n),
            door_rate: (!doors.is_empty())
                .then(|| rate(doors.iter().filter(|&&d| d).count(), doors.len())),
            final_error_mean: mean(&finals),
            final_error_p95: percentile(&finals, 0.95),
            final_estimation_error_mean: mean(&estimation),
            nees_mean: mean(&all_nees),
            nees_interval_95: [lo, hi],
            nees_mean_by_node,
            regions,
        }
    }
}

impl MonteCarlo {
    /// Runs the simulator `self.runs` times in parallel; records come back in run order
    /// and are identical for any thread count.
    pub fn execute(&self, simulator: &Simulator<'_>) -> Result<Report, SimError> {
        if self.runs == 0 {
            return Err(SimError::NoRuns);
        }
        let seed = self.seed;
        let work = || -> Vec<RunRecord> {
            (0..self.runs)
                .into_par_iter()
                .map(|i| simulator.run(seed, i))
                .collect()
        };
        let records = match self.threads {
            None => work(),
            Some(threads) => rayon::ThreadPoolBuilder::new()
                .num_threads(threads.max(1))
                .build()
                .map_err(|e| SimError::Threads(e.to_string()))?
                .install(work),
        };
        Ok(Report {
            summary: Summary::of(&records, seed),
            records,
        })
    }
}

/// One configuration's plan, executed: a row of a side-by-side comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComparisonRow {
    /// The configuration's name (e.g. `config1`).
    pub config: String,
    /// The aggregate of its runs.
    pub summary: Summary,
}

/// Executes the plans of several configurations for the same task with the same number
/// of runs and the same master seed (so run i of every plan starts from the same true
/// start pose) and returns one row per configuration, in the order given.
pub fn compare_plans(
    plans: &[(&str, &Simulator<'_>)],
    monte_carlo: &MonteCarlo,
) -> Result<Vec<ComparisonRow>, SimError> {
    plans
        .iter()
        .map(|(config, simulator)| {
            Ok(ComparisonRow {
                config: (*config).to_string(),
                summary: monte_carlo.execute(simulator)?.summary,
            })
        })
        .collect()
}

/// One line for a benchmark table: success and collision rates of each row side by side,
/// e.g. `success config1 0.145 | config4 0.075; collision config1 0.855 | config4 0.925
/// (200 runs each, seed 1)`.
pub fn comparison_line(rows: &[ComparisonRow]) -> String {
    let side_by_side = |value: fn(&Summary) -> f64| {
        rows.iter()
            .map(|r| format!("{} {:.3}", r.config, value(&r.summary)))
            .collect::<Vec<_>>()
            .join(" | ")
    };
    let (runs, seed) = rows
        .first()
        .map_or((0, 0), |r| (r.summary.runs, r.summary.seed));
    format!(
        "success {}; collision {} ({runs} runs each, seed {seed})",
        side_by_side(|s| s.success_rate),
        side_by_side(|s| s.collision_rate)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(success_rate: f64, collision_rate: f64) -> Summary {
        Summary {
            runs: 200,
            seed: 1,
            success_rate,
            collision_rate,
            door_rate: None,
            final_error_mean: 0.0,
            final_error_p95: 0.0,
            final_estimation_error_mean: 0.0,
            nees_mean: 3.0,
            nees_interval_95: [2.7, 3.3],
            nees_mean_by_node: Vec::new(),
            regions: Vec::new(),
        }
    }

    fn record(
        run: usize,
        collided: bool,
        reached: bool,
        door: Option<bool>,
        error: f64,
    ) -> RunRecord {
        use crate::run::{CollisionEvent, LegRecord, NodeRecord};
        RunRecord {
            run,
            success: reached && !collided,
            collided,
            collision: collided.then_some(CollisionEvent {
                leg: 0,
                position: [0.0, 0.0],
            }),
            legs: vec![LegRecord {
                action: "(goto_region r s c1)".into(),
                region: "c1".into(),
                reached,
                entered_through_door: door,
                truth: [0.0; 3],
                estimate: [0.0; 3],
                goal_error: error,
            }],
            final_error: error,
            final_estimation_error: error / 2.0,
            nodes: vec![NodeRecord {
                leg: 0,
                truth: [0.0; 3],
                estimate: [0.0; 3],
                covariance: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                nees: Some(run as f64),
            }],
            trace: Vec::new(),
        }
    }

    #[test]
    fn summary_counts_by_hand() {
        // 20 runs: errors 1..=20 m; runs 0..4 collide; runs 0..6 miss the goal; the door
        // is used by every run that entered cleanly (runs 6..20), none for runs 0..6.
        let records: Vec<RunRecord> = (0..20)
            .map(|i| record(i, i < 4, i >= 6, Some(i >= 6), (i + 1) as f64))
            .collect();
        let s = Summary::of(&records, 7);
        assert_eq!(s.runs, 20);
        assert_eq!(s.seed, 7);
        assert_eq!(s.success_rate, 14.0 / 20.0);
        assert_eq!(s.collision_rate, 4.0 / 20.0);
        assert_eq!(s.door_rate, Some(14.0 / 20.0));
        assert_eq!(s.final_error_mean, 10.5);
        assert_eq!(s.final_error_p95, 19.0); // nearest rank: the 19th of 20
        assert_eq!(s.final_estimation_error_mean, 5.25);
        assert_eq!(s.nees_mean, 9.5); // mean of 0..19
        assert_eq!(s.nees_mean_by_node, vec![9.5]);
        assert_eq!(s.regions[0].reached_rate, 14.0 / 20.0);
        assert_eq!(s.regions[0].collision_rate, 4.0 / 20.0);
        assert_eq!(s.regions[0].door_rate, Some(14.0 / 20.0));
    }

    #[test]
    fn comparison_line_puts_rates_side_by_side() {
        let rows = [
            ComparisonRow {
                config: "config1".into(),
                summary: summary(0.145, 0.855),
            },
            ComparisonRow {
                config: "config4".into(),
                summary: summary(0.5, 0.25),
            },
        ];
        assert_eq!(
            comparison_line(&rows),
            "success config1 0.145 | config4 0.500; collision config1 0.855 | config4 0.250 \
             (200 runs each, seed 1)"
        );
    }
}
