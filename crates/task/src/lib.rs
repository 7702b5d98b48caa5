//! Task planner for tmpnav.
//!
//! Owns: grounding a parsed PDDL domain and problem ([`ground`]), the search state (facts,
//! numeric fluents, attachment state; [`task`]), heuristics ([`heuristic`]), A* / weighted
//! A* / greedy search ([`search`]), the sequential schedule of durative actions and its
//! IPC plan output ([`plan_output`]), and the [`attachment::Attachment`] trait through
//! which semantic attachments (motion-cost plugins) are called (every alternative of a call
//! a successor: [`outcomes`]), with the check that an
//! attachment's fluent names are the domain's ([`binding`]). It knows nothing of
//! geometry and nothing of the plugin ABI: `tmpnav-host` adapts a loaded plugin to
//! [`attachment::Attachment`]. Plans are checked by `tmpnav-validate`, on the lifted
//! model, with no code shared with the grounding here.
//!
//! The pieces follow Fast Downward's split: grounding (the translator) produces a
//! [`task::Task`]; heuristics see only its delete relaxation; the search sees only the
//! task, a heuristic and, optionally, an attachment. [`solve`] runs the three (the greedy
//! searches through a goal agenda first, [`goal_agenda`], and on temporal tasks on for a
//! while after the first plan for a shorter schedule, [`schedule_continuation`]), and
//! drops the actions a plan not proven optimal does not need ([`plan_improvement`]).

pub mod attachment;
pub mod binding;
#[cfg(test)]
mod corpus_tasks;
pub mod costs;
pub mod goal_agenda;
pub mod ground;
pub mod heuristic;
pub mod outcomes;
pub mod plan_improvement;
pub mod plan_output;
pub mod schedule;
pub mod schedule_continuation;
pub mod search;
pub mod task;
mod total_order;
mod transition;

use attachment::Attachment;

/// Why [`solve`] could not run a search to its end.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    /// Grounding refused the input.
    #[error(transparent)]
    Ground(#[from] ground::GroundError),
    /// The search failed (attachment fault, negative cost, ...).
    #[error(transparent)]
    Search(#[from] search::SearchError),
}

/// What [`solve_with`] may add to the search it is asked for (both by default, as
/// [`solve`] does).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Additions {
    /// The greedy searches with LAMA's heuristic try the goal agenda first, with three
    /// quarters of the time limit ([`goal_agenda`]).
    pub goal_agenda: bool,
    /// The greedy searches on a task with durative actions and a metric reading
    /// `total-time` go on briefly after the first plan for a shorter schedule
    /// ([`schedule_continuation`]; after a plan of the goal agenda, a search from the
    /// start for as long, keeping the shorter schedule).
    pub schedule_continuation: bool,
}

impl Default for Additions {
    fn default() -> Self {
        Additions {
            goal_agenda: true,
            schedule_continuation: true,
        }
    }
}

/// Ground `problem` over `domain` and search it, calling `attachment` (when given) for
/// the operators that read its indirect fluents. Returns the grounded task (to print the
/// plan) and the search result. Without an attachment and unless anytime, the greedy
/// searches use the [`Additions`]: the goal agenda, and the continuation for a shorter
/// schedule; [`solve_with`] can turn them off.
pub fn solve(
    domain: &tmpnav_pddl::Domain,
    problem: &tmpnav_pddl::Problem,
    attachment: Option<&dyn Attachment>,
    options: &search::Options,
) -> Result<(task::Task, search::SearchResult), SolveError> {
    solve_with(domain, problem, attachment, options, Additions::default())
}

/// [`solve`], with the [`Additions`] `additions` allowed.
pub fn solve_with(
    domain: &tmpnav_pddl::Domain,
    problem: &tmpnav_pddl::Problem,
    attachment: Option<&dyn Attachment>,
    options: &search::Options,
    additions: Additions,
) -> Result<(task::Task, search::SearchResult), SolveError> {
    let task = ground::ground(domain, problem, attachment)?;
    let started = std::time::Instant::now();
    let plain = attachment.is_none()
        && matches!(
            options.search,
            search::SearchKind::Greedy | search::SearchKind::LazyGreedy
        )
        && !options.anytime;
    let continued =
        plain && additions.schedule_continuation && schedule_continuation::applies(&task);
    let ordinary = |options: &search::Options| {
        if continued {
            schedule_continuation::search(&task, options)
        } else {
            search::search(&task, attachment, options)
        }
    };
    let agenda =
        plain && additions.goal_agenda && options.heuristic == heuristic::HeuristicKind::Lama;
    let mut result = if agenda {
        // Three quarters of the time for the agenda, the rest (at least) for the ordinary
        // search: on the depots instances, where the agenda applies, the ordinary search
        // solved nothing the agenda did not, and depots-numeric 6 took 3.6-5.2 s (wall,
        // grounding included) under load, so half the limit was not always enough.
        let budget = options.limits.time_limit.map(|t| t * 3 / 4);
        match goal_agenda::search(&task, options, budget)? {
            (Some(mut r), _) => {
                if continued {
                    r = schedule_continuation::after_agenda(&task, options, r)?;
                }
                if let (Some(hook), search::Outcome::Solved { plan, .. }) =
                    (&options.on_plan, &r.outcome)
                {
                    (hook.0)(plan, &r.stats);
                }
                r
            }
            (None, spent) => {
                let limits = search::Limits {
                    time_limit: options
                        .limits
                        .time_limit
                        .map(|t| t.saturating_sub(started.elapsed())),
                    max_nodes: options
                        .limits
                        .max_nodes
                        .map(|m| m.saturating_sub(spent.expanded)),
                    ..options.limits.clone()
                };
                let mut r = ordinary(&search::Options {
                    limits,
                    ..options.clone()
                })?;
                r.stats.expanded += spent.expanded;
                r.stats.generated += spent.generated;
                r.stats.evaluated += spent.evaluated;
                r
            }
        }
    } else {
        ordinary(options)?
    };
    // A plan not proven optimal may carry actions it does not need.
    let unproven = match &mut result.outcome {
        search::Outcome::Solved {
            plan,
            optimal: false,
        } => Some(plan),
        search::Outcome::LimitReached {
            best: Some(plan), ..
        } => Some(plan),
        _ => None,
    };
    if let Some(plan) = unproven {
        let (shorter, removed) = plan_improvement::eliminate_redundant_actions(&task, plan);
        *plan = shorter;
        result.stats.eliminated_actions = removed as u64;
    }
    Ok((task, result))
}
