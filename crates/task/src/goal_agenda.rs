//! A goal agenda for the greedy searches (after Koehler & Hoffmann's, JAIR 2000, which FF
//! uses): the goal facts are put in an order that respects the orderings between goal
//! landmarks ([`crate::heuristic::landmarks`]: reasonable, greedy-necessary and natural),
//! and the search reaches the first goal, then, from the state it ended in, the first two,
//! and so on; the last search has the task's whole goal. The plan is the concatenation of
//! the searches' plans, replayed from the initial state in the sequential schedule of the
//! search, so it is a plan of the task by construction.
//!
//! **The order.** A goal landmark's *stage* is 0 when no goal landmark is ordered before
//! it, and otherwise one more than the greatest stage of those ordered before it ([`goal_stages`];
//! a natural ordering from a landmark true initially does not count). Goals are taken stage
//! by stage, within a stage in the landmark graph's order. With fewer than two stages (no
//! ordering among the goals), or when the orderings among the goals form a cycle, there is
//! no agenda. Koehler & Hoffmann's agenda adds a whole stage at a time; one goal at a time
//! solved more of the shipped IPC-2002 depots instances (measured; see the repository README).
//!
//! **What it is not.** It is incomplete: a search may end in a state from which the later
//! goals cannot be reached (a resource used up, an irreversible step), and it gives up the
//! goals it has reached only when the search for the next goal needs to. A search without
//! a plan (or that runs out of the agenda's share of the time) ends the agenda, and the
//! ordinary search then runs on the whole task from the initial state with the time left
//! ([`crate::solve`] does this). Nothing is claimed of the plan's cost: each goal is
//! reached greedily, as the ordinary greedy search reaches them.

use crate::heuristic::landmarks::LandmarkGraph;
use crate::plan_improvement::sequential_plan;
use crate::search::{Limits, Options, Outcome, SearchError, SearchResult, Stats};
use crate::task::{Condition, FactId, OpId, Task};
use std::time::{Duration, Instant};

/// The goal facts of the task of `graph` by stage (see the module docs): `stages[k]` are
/// the goal facts of stage `k`. Empty when there is no agenda.
pub fn goal_stages(graph: &LandmarkGraph) -> Vec<Vec<FactId>> {
    let lms = &graph.landmarks;
    let goals: Vec<usize> = (0..lms.len()).filter(|&i| lms[i].is_goal).collect();
    // Goal landmarks ordered directly before each goal landmark.
    let preds: Vec<Vec<usize>> = goals
        .iter()
        .map(|&i| {
            let l = &lms[i];
            let natural = l.natural.iter().filter(|&&j| !lms[j].in_init);
            l.reasonable
                .iter()
                .chain(&l.greedy_necessary)
                .chain(natural)
                .filter_map(|&j| goals.iter().position(|&g| g == j))
                .collect()
        })
        .collect();
    // Longest-path layering; more rounds than goals means a cycle.
    let mut stage = vec![0usize; goals.len()];
    let mut rounds = 0;
    loop {
        let mut changed = false;
        for k in 0..goals.len() {
            let s = preds[k].iter().map(|&p| stage[p] + 1).max().unwrap_or(0);
            if s > stage[k] {
                stage[k] = s;
                changed = true;
            }
        }
        if !changed {
            break;
        }
        rounds += 1;
        if rounds > goals.len() {
            return Vec::new();
        }
    }
    let last = stage.iter().copied().max().unwrap_or(0);
    if last == 0 {
        return Vec::new();
    }
    let mut stages = vec![Vec::new(); last + 1];
    for (k, &i) in goals.iter().enumerate() {
        stages[stage[k]].push(lms[i].fact);
    }
    stages
}

/// Add `s`'s counters of the search itself to `total`.
fn add_stats(total: &mut Stats, s: &Stats) {
    total.expanded += s.expanded;
    total.generated += s.generated;
    total.evaluated += s.evaluated;
}

/// Run the goal agenda of `task` (module docs) with `options` (no attachment), all its
/// searches together within `budget` (or the options' own time limit when `None`) and
/// within the options' node limit. `Ok((Some(result), _))`: a plan
/// of the whole task, the counters summed over the searches; `Ok((None, counters))`: there
/// is no agenda, or a search found no plan within the budget.
pub fn search(
    task: &Task,
    options: &Options,
    budget: Option<Duration>,
) -> Result<(Option<SearchResult>, Stats), SearchError> {
    let mut stats = Stats::default();
    // The goals one at a time, stage after stage.
    let order: Vec<FactId> = goal_stages(&LandmarkGraph::new(task))
        .into_iter()
        .flatten()
        .collect();
    if order.is_empty() {
        return Ok((None, stats));
    }
    let started = Instant::now();
    let mut ops: Vec<OpId> = Vec::new();
    let mut state = task.init.clone();
    let mut required: Vec<Condition> = Vec::new();
    let mut name = "";
    for (k, &goal) in order.iter().enumerate() {
        required.push(Condition::Fact(goal));
        let mut stage_task = task.clone();
        stage_task.init = state.clone();
        if k + 1 < order.len() {
            stage_task.goal = Condition::And(required.clone());
        }
        // What is left of the budget and of the node limit, for all the searches.
        let time_limit = match budget.or(options.limits.time_limit) {
            Some(b) => match b.checked_sub(started.elapsed()) {
                Some(left) if !left.is_zero() => Some(left),
                _ => return Ok((None, stats)),
            },
            None => None,
        };
        let max_nodes = match options.limits.max_nodes {
            Some(m) if m <= stats.expanded => return Ok((None, stats)),
            Some(m) => Some(m - stats.expanded),
            None => None,
        };
        let stage_options = Options {
            limits: Limits {
                time_limit,
                max_nodes,
                ..options.limits.clone()
            },
            anytime: false,
            on_plan: None,
            ..options.clone()
        };
        let result = crate::search::search(&stage_task, None, &stage_options)?;
        add_stats(&mut stats, &result.stats);
        name = result.heuristic;
        let Outcome::Solved { plan, .. } = result.outcome else {
            return Ok((None, stats));
        };
        for step in &plan.steps {
            state = match task.apply(&task.operators[step.op], &state, None) {
                Ok(t) => t.state,
                Err(_) => return Ok((None, stats)),
            };
            ops.push(step.op);
        }
    }
    let Some(plan) = sequential_plan(task, &ops) else {
        return Ok((None, stats));
    };
    // The initial state's value for the whole goal, as the ordinary search reports it
    // (the stages' own values are for their goals).
    let lower = crate::costs::lower_bounds(task, None)?;
    let initial_h = options
        .heuristic
        .build(options.heuristic.relax(task, &lower))
        .evaluate(&task.init, None);
    stats.time = started.elapsed();
    Ok((
        Some(SearchResult {
            outcome: Outcome::Solved {
                plan,
                optimal: false,
            },
            bound: None,
            stats: stats.clone(),
            heuristic: name,
            initial_h,
        }),
        stats,
    ))
}
