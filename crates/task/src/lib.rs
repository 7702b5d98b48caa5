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
//! searches through a goal agenda first, [`goal_agenda`]), and drops the actions a plan
//! not proven optimal does not need ([`plan_improvement`]).

pub mod attachment;
pub mod binding;
pub mod costs;
pub mod goal_agenda;
pub mod ground;
pub mod heuristic;
pub mod outcomes;
pub mod plan_improvement;
pub mod plan_output;
pub mod schedule;
pub mod search;
pub mod task;
mod total_order;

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

/// Ground `problem` over `domain` and search it, calling `attachment` (when given) for
/// the operators that read its indirect fluents. Returns the grounded task (to print the
/// plan) and the search result. The greedy searches with LAMA's heuristic and no
/// attachment, when not anytime, first try the goal agenda ([`goal_agenda`]) with half
/// the time limit; [`solve_with`] can turn it off.
pub fn solve(
    domain: &tmpnav_pddl::Domain,
    problem: &tmpnav_pddl::Problem,
    attachment: Option<&dyn Attachment>,
    options: &search::Options,
) -> Result<(task::Task, search::SearchResult), SolveError> {
    solve_with(domain, problem, attachment, options, true)
}

/// [`solve`], with the goal agenda allowed (`goal_agenda`) or not.
pub fn solve_with(
    domain: &tmpnav_pddl::Domain,
    problem: &tmpnav_pddl::Problem,
    attachment: Option<&dyn Attachment>,
    options: &search::Options,
    goal_agenda: bool,
) -> Result<(task::Task, search::SearchResult), SolveError> {
    let task = ground::ground(domain, problem, attachment)?;
    let started = std::time::Instant::now();
    let agenda = attachment.is_none()
        && goal_agenda
        && matches!(
            options.search,
            search::SearchKind::Greedy | search::SearchKind::LazyGreedy
        )
        && options.heuristic == heuristic::HeuristicKind::Lama
        && !options.anytime;
    let mut result = if agenda {
        // Half the time for the agenda; the rest, at least, for the ordinary search.
        let budget = options.limits.time_limit.map(|t| t / 2);
        match goal_agenda::search(&task, options, budget)? {
            (Some(r), _) => {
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
                    ..options.limits.clone()
                };
                let mut r = search::search(
                    &task,
                    attachment,
                    &search::Options {
                        limits,
                        ..options.clone()
                    },
                )?;
                r.stats.expanded += spent.expanded;
                r.stats.generated += spent.generated;
                r.stats.evaluated += spent.evaluated;
                r
            }
        }
    } else {
        search::search(&task, attachment, options)?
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
