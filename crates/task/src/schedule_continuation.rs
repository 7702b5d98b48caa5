//! A greedy search that goes on, briefly, after its first plan for a plan of a shorter
//! *schedule*: on a task with durative actions whose metric reads `total-time`, the
//! search's costs are those of sequential schedules ([`crate::schedule`]), but the plan
//! is printed scheduled concurrently, and a greedy search's first plan often leaves one
//! agent doing what two could do side by side.
//!
//! **What it does.** The search runs in its anytime mode ([`crate::search::Options::anytime`]:
//! after a plan, every node whose g is not below the plan's sequential cost is dropped,
//! and each cheaper plan is reported). Before the first plan that is the ordinary search,
//! node for node, so the first plan is the one the ordinary search returns. Once it is
//! found (after `n₁` expansions and `t₁` of search), the search goes on for
//! `min(max(2·n₁, 1,000), 100,000)` more expansions, so that the plan kept depends on the
//! search alone, not on the machine's speed; under a time limit it also never goes past
//! a tenth of the time the limit leaves after `t₁` (nor past the limit), which only a run
//! near its limit meets. Of the plans it reported, each is
//! stripped of its redundant actions ([`crate::plan_improvement`]) and scheduled, and the
//! one with the least scheduled metric is kept (ties: the earliest). When the search ends
//! by itself first, its last plan is the optimum among sequential schedules, as in the
//! anytime mode; it is then kept and still reported optimal only if it is also the one of
//! the least scheduled metric.
//!
//! After a plan of the goal agenda ([`crate::goal_agenda`]), found after `n₁` expansions
//! and `t₁`, the same search runs from the initial state for as many expansions as that
//! rule gives `n₁` (its own continuation included) and no longer than it gives `t₁`, and
//! the plan of the least scheduled metric of its plans and the agenda's is kept
//! ([`after_agenda`]).
//!
//! **What is reported.** The result's `stats.time` is the whole search's, and
//! `stats.first_plan_time` and `stats.kept_plan_time` say when the first plan and the plan
//! kept were found. A search stopped by the user (the stop flag) or by a limit after its
//! first plan returns the best plan found, as solved (not optimal), as the ordinary search
//! would have returned its first.

use crate::plan_improvement::eliminate_redundant_actions;
use crate::schedule::schedule;
use crate::search::{Options, Outcome, Plan, PlanHook, SearchError, SearchResult, Stats};
use crate::task::{Metric, Sense, Task};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The least continuation after the first plan, in expansions.
const MIN_CONTINUATION: u64 = 1_000;
/// The most.
const MAX_CONTINUATION: u64 = 100_000;

/// Whether `task` is one this applies to: durative actions and a metric reading
/// `total-time`.
pub fn applies(task: &Task) -> bool {
    task.has_durative_actions() && task.metric_uses_time()
}

/// How many more expansions to go on for after a first plan found after `expanded`.
pub fn continuation_nodes(expanded: u64) -> u64 {
    expanded
        .saturating_mul(2)
        .clamp(MIN_CONTINUATION, MAX_CONTINUATION)
}

/// The most time to go on for after a first plan found `first` into a search limited to
/// `limit` (a tenth of what the limit leaves; none without a limit).
pub fn continuation_time(first: Duration, limit: Option<Duration>) -> Option<Duration> {
    limit.map(|l| l.saturating_sub(first) / 10)
}

/// The plans the search reported, with when.
#[derive(Default)]
struct Reported {
    plans: Vec<(Plan, Duration)>,
    deadline: Option<Instant>,
}

/// The scheduled metric of `plan`, in the minimised sense, after its redundant actions
/// are dropped; `None` when it cannot be scheduled (it would not be a plan).
fn scheduled_cost(task: &Task, plan: &Plan) -> Option<f64> {
    let (shorter, _) = eliminate_redundant_actions(task, plan);
    let s = schedule(task, &shorter).ok()?;
    Some(match &task.metric {
        Metric::Expression {
            sense: Sense::Maximize,
            ..
        } => -s.plan.metric,
        _ => s.plan.metric,
    })
}

/// Search `task` (no attachment) with `options` (a greedy search, not anytime) as the
/// module docs say.
pub fn search(task: &Task, options: &Options) -> Result<SearchResult, SearchError> {
    let started = Instant::now();
    let limit = options.limits.time_limit;
    let reported = Arc::new(Mutex::new(Reported::default()));
    let stop = Arc::new(AtomicBool::new(false));
    let budget = Arc::new(AtomicU64::new(u64::MAX));
    let hook = {
        let reported = Arc::clone(&reported);
        let budget = Arc::clone(&budget);
        PlanHook(Arc::new(move |plan: &Plan, stats: &Stats| {
            let at = started.elapsed();
            if let Ok(mut r) = reported.lock() {
                if r.plans.is_empty() {
                    let more = continuation_nodes(stats.expanded);
                    budget.store(stats.expanded.saturating_add(more), Ordering::Relaxed);
                    r.deadline = continuation_time(at, limit).map(|t| Instant::now() + t);
                }
                r.plans.push((plan.clone(), at));
            }
        }))
    };
    let mut limits = options.limits.clone();
    limits.stop = Some(Arc::clone(&stop));
    limits.node_budget = Some(Arc::clone(&budget));
    let inner = Options {
        anytime: true,
        on_plan: Some(hook),
        limits,
        ..options.clone()
    };
    let user_stop = options.limits.stop.clone();
    let done = AtomicBool::new(false);
    let result = std::thread::scope(|scope| {
        // The watchdog: stops the search at the deadline, or when the user's flag is set.
        scope.spawn(|| {
            while !done.load(Ordering::Relaxed) {
                let user = user_stop
                    .as_ref()
                    .is_some_and(|s| s.load(Ordering::Relaxed));
                let due = reported
                    .lock()
                    .ok()
                    .and_then(|r| r.deadline)
                    .is_some_and(|d| Instant::now() >= d);
                if user || due {
                    stop.store(true, Ordering::Relaxed);
                    break;
                }
                std::thread::sleep(Duration::from_millis(1));
            }
        });
        let result = crate::search::search(task, None, &inner);
        done.store(true, Ordering::Relaxed);
        result
    })?;
    let plans = match Arc::try_unwrap(reported) {
        Ok(m) => m.into_inner().map(|r| r.plans).unwrap_or_default(),
        Err(shared) => shared.lock().map(|r| r.plans.clone()).unwrap_or_default(),
    };
    let Some(first_at) = plans.first().map(|(_, at)| *at) else {
        return Ok(result);
    };
    let mut best: Option<(f64, usize)> = None;
    for (i, (plan, _)) in plans.iter().enumerate() {
        if let Some(c) = scheduled_cost(task, plan)
            && best.is_none_or(|(b, _)| c < b - 1e-9)
        {
            best = Some((c, i));
        }
    }
    let kept = best.map_or(0, |(_, i)| i);
    let (plan, kept_at) = plans[kept].clone();
    let proven = matches!(result.outcome, Outcome::Solved { optimal: true, .. });
    let optimal = proven && kept + 1 == plans.len();
    let mut stats = result.stats;
    // One clock for the three times (the search's own starts a little later).
    stats.time = started.elapsed();
    stats.first_plan_time = Some(first_at);
    stats.kept_plan_time = Some(kept_at);
    let outcome = Outcome::Solved {
        plan: plan.clone(),
        optimal,
    };
    if let Some(hook) = &options.on_plan {
        (hook.0)(&plan, &stats);
    }
    Ok(SearchResult {
        outcome,
        bound: if optimal { result.bound } else { None },
        stats,
        heuristic: result.heuristic,
        initial_h: result.initial_h,
    })
}

/// After the goal agenda's plan (`agenda`, found in `agenda.stats.time` after
/// `agenda.stats.expanded` expansions): the search of [`search`] from the initial state,
/// limited to the continuation that gives ([`continuation_nodes`],
/// [`continuation_time`]), and of its plan and the agenda's, the one of the least scheduled
/// metric (ties: the agenda's). The counters add up; `first_plan_time` is the agenda's.
pub fn after_agenda(
    task: &Task,
    options: &Options,
    agenda: SearchResult,
) -> Result<SearchResult, SearchError> {
    let Outcome::Solved { plan, .. } = &agenda.outcome else {
        return Ok(agenda);
    };
    let found = agenda.stats.time;
    let time = continuation_time(found, options.limits.time_limit);
    if time.is_some_and(|t| t.is_zero()) {
        return Ok(agenda);
    }
    let mut limits = options.limits.clone();
    limits.time_limit = time;
    // The agenda's expansions count against the caller's node limit too.
    let nodes = continuation_nodes(agenda.stats.expanded);
    let nodes = limits.max_nodes.map_or(nodes, |m| {
        m.saturating_sub(agenda.stats.expanded).min(nodes)
    });
    if nodes == 0 {
        return Ok(agenda);
    }
    limits.max_nodes = Some(nodes);
    let inner = Options {
        limits,
        on_plan: None,
        ..options.clone()
    };
    // A failing continuation leaves the agenda's plan standing.
    let Ok(other) = search(task, &inner) else {
        return Ok(agenda);
    };
    let mut stats = agenda.stats.clone();
    stats.expanded += other.stats.expanded;
    stats.generated += other.stats.generated;
    stats.evaluated += other.stats.evaluated;
    stats.time = found + other.stats.time;
    stats.first_plan_time = Some(found);
    stats.kept_plan_time = Some(found);
    let mut result = SearchResult {
        stats,
        ..agenda.clone()
    };
    if let Outcome::Solved {
        plan: later,
        optimal,
    } = &other.outcome
        && let (Some(a), Some(b)) = (scheduled_cost(task, plan), scheduled_cost(task, later))
        && b < a - 1e-9
    {
        result.outcome = Outcome::Solved {
            plan: later.clone(),
            optimal: *optimal,
        };
        result.bound = other.bound;
        result.stats.kept_plan_time = Some(found + other.stats.kept_plan_time.unwrap_or_default());
    }
    Ok(result)
}
