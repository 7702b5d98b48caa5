//! Forward state-space search: A*, weighted A*, greedy best-first, each optionally anytime.
//!
//! A search node holds a [`State`] (facts and numeric fluents) and the attachment state;
//! duplicates are detected on all three (the attachment state through
//! [`Attachment::state_key`]). A node reached again more cheaply is reopened, which keeps
//! A* optimal with admissible but inconsistent heuristics (LM-cut is not consistent) and
//! keeps the proven bound of every mode valid: while the search runs, some open node lies
//! on an optimal path with its optimal g, so `min over open (g + h_admissible)` never
//! exceeds the optimum (`h_admissible` = the heuristic when it is admissible, else 0).
//!
//! Applying an operator that reads an indirect fluent calls
//! [`Attachment::evaluate_alternatives`] (through [`crate::outcomes::gather`], every
//! alternative) with the trigger arguments the operator raised at start; the answer is
//! cached by (operator, state key). **Every feasible alternative is a successor** of its
//! own, with its own indirect values, cost and attachment state: the operator is a choice
//! among the outcomes the attachment found, and since each is a search node like any
//! other, A*'s optimum (and every bound below) is over all of them. The node records
//! which alternative it took (its position), so that the plan can show that alternative's
//! motion. An attachment without alternatives answers with its one
//! [`Attachment::evaluate`] answer. An infeasible alternative prunes only itself. When the
//! attachment is [`Attachment::thread_safe`], the uncached calls of one expansion run on
//! several threads (`std::thread::scope`), unless its calls turn out quicker than a thread
//! costs to start.
//!
//! **Deferred calls** ([`Options::lazy_calls`], on by default). A successor by an operator
//! that calls the attachment, whose state does not depend on the attachment's values and
//! whose cost grows with them, enters the open list on the bound of the attachment's
//! `lower_bound` values, and the call is made when that entry is popped (see
//! `deferred_calls.rs` for why A* stays optimal). Most such entries of an A* search are
//! never popped: their bound already exceeds the optimum.
//!
//! **Dominance pruning.** When the attachment answers [`Attachment::dominates`], a new node
//! whose facts and fluents equal those of an existing node `m` with `g(m) ≤ g(new)` and
//! whose attachment state is dominated by `m`'s is dropped. Only nodes of the same
//! [`Attachment::dominance_key`] are compared (the attachment promises that states of
//! different keys never dominate each other), so a new node is tested against its class,
//! not against every node of its facts. That is sound: the facts and
//! fluents being equal, every operator sequence applicable after the new node is applicable
//! after `m` (the attachment promises that a continuation feasible from the dominated state
//! is feasible from the dominating one, at no greater cost), so the best solution through
//! `m` costs no more than the best through the new node, and `m` is never dropped itself.
//! When the attachment also answers [`Attachment::dominance_bounds`] (ABI 1.3), each class
//! keeps its members' bounds in contiguous memory beside its cost order, and a member whose
//! bounds and the new node's rule the pair out is skipped without asking `dominates` (by
//! the promise it would answer no): the same nodes are pruned, with fewer calls
//! ([`Options::dominance_bounds`] switches the prefilter off; [`Stats::dominates_calls`]
//! and [`Stats::ruled_out_by_bounds`] count both sides).
//!
//! **Deferred evaluation** ([`SearchKind::LazyGreedy`]). A successor is generated (and its
//! attachment called) as in the other modes, but its heuristic is not: it enters the open
//! list at its parent's h, and is evaluated when it is popped, before it is expanded (a
//! dead end is then dropped). Most successors of a greedy search are never popped, so
//! most evaluations are saved, at the price of a less informed order among siblings; the
//! preferred operators of the parent decide which of them go to the preferred queue,
//! which gets [`PREFERRED_BOOST`] extra pops whenever a popped node improves on the best h
//! so far (Richter & Helmert 2009). Nothing is claimed of the plan's cost.
//!
//! **Type-based exploration** ([`Options::exploration`], on by default for the greedy
//! searches). Besides the heap on h and the preferred operators' heap, the open list keeps
//! every node in a bucket of its type `(h, g)`, and every third pop takes a random node
//! of a random bucket (Xie, Müller, Holte & Imai, AAAI 2014), from a seeded generator, so
//! a search is still deterministic. It reaches nodes outside the plateau or local minimum
//! the heap is stuck in. It changes only which plan a greedy search finds first; A* and
//! weighted A* never use it.
//!
//! **Anytime.** With [`Options::anytime`] a search does not stop at its first plan: goal
//! nodes are kept as the incumbent and not expanded, and every node popped whose
//! `g + h_admissible` is not below the incumbent's g is dropped (action costs are
//! non-negative, so nothing beyond it can be cheaper). Each better plan is reported to
//! [`Options::on_plan`] as soon as it is generated. When the open list runs dry the
//! incumbent is optimal: every dropped node was bounded by it, was a dead end, or was
//! dominated. A limit or Ctrl-C returns the incumbent as the best plan so far. A* with an
//! admissible heuristic is optimal at its first plan, so there it changes nothing.
//!
//! The search is split by concern: the open list ([`open_list`]), the node registry with
//! its duplicate and dominance index ([`registry`]), the successor generator
//! ([`successors`]), the heuristic cache ([`heuristic_cache`]), the attachment-call cache
//! ([`attachment_calls`]), the expansion of one node ([`expansion`]), the driver that pops,
//! checks limits and ends the search ([`driver`]), the replay of a path into a plan
//! ([`plan_extraction`]), and LAMA's landmark count beside h_FF in the greedy searches
//! ([`landmark_guidance`]).

mod attachment_calls;
mod deferred_calls;
mod driver;
mod expansion;
mod heuristic_cache;
mod landmark_guidance;
mod open_list;
mod plan_extraction;
mod registry;
mod state_store;
mod stepwise;
mod successors;

pub use driver::search;

/// The maps of one search hash states and keys millions of times: foldhash's fast hasher
/// (hashbrown's default) rather than SipHash, which a search needs no protection from
/// (measured: SipHash was 12 % of the office demo's time).
pub(super) type FastMap<K, V> = std::collections::HashMap<K, V, foldhash::fast::RandomState>;
pub use plan_extraction::round_to_grid;

use crate::attachment::{AttachmentError, AttachmentState};
use crate::heuristic::HeuristicKind;
use crate::task::OpId;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64};
use std::time::Duration;

/// Which search algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SearchKind {
    /// A*: optimal with an admissible heuristic. Ties on f are broken on lower h.
    AStar,
    /// Weighted A* (f = g + w·h); with an admissible heuristic the cost is within w of
    /// the optimum. Uses preferred operators when the heuristic gives them.
    WeightedAStar,
    /// Greedy best-first on h (ties on lower g), with preferred operators.
    Greedy,
    /// Greedy best-first with deferred evaluation (Fast Downward's `lazy_greedy`): a
    /// successor enters the open list at its parent's h and is evaluated only when it is
    /// popped; preferred successors have a queue of their own, boosted for
    /// [`PREFERRED_BOOST`] pops whenever a new best h is reached.
    LazyGreedy,
}

/// Pops of the preferred queue granted to a lazy greedy search on each new best h
/// (Fast Downward's and LAMA's `boost=1000`).
pub const PREFERRED_BOOST: u32 = 1000;

impl std::str::FromStr for SearchKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "astar" => Ok(SearchKind::AStar),
            "wastar" => Ok(SearchKind::WeightedAStar),
            "gbfs" => Ok(SearchKind::Greedy),
            "lazy-gbfs" => Ok(SearchKind::LazyGreedy),
            other => Err(format!(
                "unknown search `{other}` (expected astar, wastar, gbfs or lazy-gbfs)"
            )),
        }
    }
}

/// Limits that stop a search cleanly.
#[derive(Debug, Clone, Default)]
pub struct Limits {
    /// Maximum number of expanded nodes.
    pub max_nodes: Option<u64>,
    /// Maximum wall-clock time.
    pub time_limit: Option<Duration>,
    /// Maximum (estimated) memory of the search space in bytes.
    pub max_memory: Option<u64>,
    /// Set from outside (e.g. a Ctrl-C handler) to stop the search.
    pub stop: Option<Arc<AtomicBool>>,
    /// A number of expanded nodes the search stops at (as at `max_nodes`), which may be
    /// set while it runs: the schedule continuation sets it at the first plan, so that how
    /// far it goes on depends on the search alone, not on the machine's speed.
    pub node_budget: Option<Arc<AtomicU64>>,
}

/// Search options.
#[derive(Debug, Clone)]
pub struct Options {
    /// The algorithm.
    pub search: SearchKind,
    /// The heuristic.
    pub heuristic: HeuristicKind,
    /// The weight of weighted A* (ignored otherwise).
    pub weight: f64,
    /// Limits.
    pub limits: Limits,
    /// Threads for attachment calls (1 = serial); used only when the attachment is
    /// thread-safe.
    pub threads: usize,
    /// Keep searching after the first plan, for better ones, until the incumbent is proven
    /// optimal or a limit stops the search (see the module docs).
    pub anytime: bool,
    /// Called whenever the best plan in hand improves (in every mode; with
    /// [`Options::anytime`] once per improvement until the search ends).
    pub on_plan: Option<PlanHook>,
    /// Defer attachment calls: queue a successor on a lower bound of its alternatives'
    /// costs and call the attachment only when it is popped (see the module docs).
    pub lazy_calls: bool,
    /// The satisficing searches (GBFS, lazy GBFS) also pop from a type-based exploration
    /// queue (Xie et al.'s type-based exploration over `(h, g)`), drawn with this seed; `None`: they do not.
    pub exploration: Option<u64>,
    /// Relative cost slack of the dominance between in-progress nodes of stepwise actions
    /// (≥ 0; 0: exact): a stored node prunes a new one when the attachment says its state
    /// dominates and its g is at most `(1 + step_slack)` times the new one's. Each such
    /// pruning along an optimal plan costs at most that factor, so with an attachment whose
    /// own dominance relaxes by the same factor (the belief plugins' `epsilon`) the plan is
    /// within `(1 + step_slack)^H` of the optimum, `H` the number of steps (the proof is
    /// the belief plugins' crate docs'). `tmpnav plan` sets it to the belief plugins'
    /// `epsilon`.
    pub step_slack: f64,
    /// Ask the attachment for [`crate::attachment::Attachment::dominance_bounds`] and skip
    /// the `dominates` calls they rule out (default true). Off, every pair is asked: the
    /// same nodes are pruned and expanded, only more slowly (a test compares both).
    pub dominance_bounds: bool,
    /// Ask the steps of a walk's family (the stepwise operators of one action from one
    /// start, towards every target) in one
    /// [`crate::attachment::Attachment::evaluate_step_family`] call per expansion (default
    /// true), instead of one [`crate::attachment::Attachment::evaluate_steps`] call per
    /// member. The same nodes are expanded and the same plan found either way (a test
    /// compares both); only the calls differ.
    pub family_steps: bool,
}

/// The function behind a [`PlanHook`].
pub type PlanCallback = dyn Fn(&Plan, &Stats) + Send + Sync;

/// A callback for [`Options::on_plan`]: the new best plan and the counters so far.
#[derive(Clone)]
pub struct PlanHook(pub Arc<PlanCallback>);

impl std::fmt::Debug for PlanHook {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("PlanHook")
    }
}

impl Default for Options {
    fn default() -> Self {
        Options {
            search: SearchKind::AStar,
            heuristic: HeuristicKind::LmCut,
            weight: 2.0,
            limits: Limits::default(),
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            anytime: false,
            on_plan: None,
            lazy_calls: true,
            exploration: Some(0),
            step_slack: 0.0,
            dominance_bounds: true,
            family_steps: true,
        }
    }
}

/// One action of a plan in the sequential schedule.
#[derive(Debug, Clone)]
pub struct PlanStep {
    /// The ground operator.
    pub op: OpId,
    /// Start time.
    pub start: f64,
    /// Duration (0 for an instantaneous action).
    pub duration: f64,
    /// The attachment state before the step (for asking the attachment for the motion
    /// plan behind it), when an attachment was called.
    pub attachment_state: Option<AttachmentState>,
    /// The indirect values the attachment answered for this step.
    pub indirect_values: Option<Vec<f64>>,
    /// Which of the call's alternatives the step took: its position among every
    /// alternative [`crate::outcomes::gather`] returns for the step's call (0 for an
    /// attachment without alternatives).
    pub alternative: Option<usize>,
    /// For an action planned stepwise ([`crate::attachment::Attachment::evaluate_steps`]):
    /// its steps in order, the last the one that finished it (then `alternative` is that
    /// step's position); empty otherwise.
    pub steps: Vec<StepTaken>,
}

/// One step of a stepwise action in a plan.
#[derive(Debug, Clone)]
pub struct StepTaken {
    /// The attachment state the step was asked from (the action's start state for the
    /// first step).
    pub state: AttachmentState,
    /// The step's position among the steps of its kind the attachment answered from that
    /// state for the plan step's operator: among those in progress for every step but the
    /// last, among the finished ones for the last. (Positions among all steps would depend
    /// on the operator asked, since a walk is shared by the actions of one start.)
    pub index: usize,
}

/// A plan with its cost.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The steps, in order; successive actions are [`crate::task::EPSILON`] apart.
    pub steps: Vec<PlanStep>,
    /// The metric's value at the end of the plan, as PDDL states it (not negated).
    pub metric: f64,
    /// The end time of the last action.
    pub makespan: f64,
}

/// Which limit stopped a search.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limit {
    /// `max_nodes`.
    Nodes,
    /// `time_limit`.
    Time,
    /// `max_memory`.
    Memory,
    /// The stop flag.
    Interrupted,
}

impl std::fmt::Display for Limit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Limit::Nodes => "node limit",
            Limit::Time => "time limit",
            Limit::Memory => "memory limit",
            Limit::Interrupted => "interrupted",
        })
    }
}

/// How a search ended.
#[derive(Debug, Clone)]
pub enum Outcome {
    /// A plan was found.
    Solved {
        /// The plan.
        plan: Plan,
        /// Whether it is proven optimal (A* with an admissible heuristic).
        optimal: bool,
    },
    /// The search space was exhausted: no plan exists (given the attachment's answers).
    Unsolvable,
    /// A limit was reached.
    LimitReached {
        /// Which.
        limit: Limit,
        /// The best plan seen so far (a goal node generated but not yet expanded).
        best: Option<Plan>,
    },
}

/// Counters of a search.
#[derive(Debug, Clone, Default)]
pub struct Stats {
    /// Nodes expanded.
    pub expanded: u64,
    /// Nodes generated (successors created, duplicates included).
    pub generated: u64,
    /// Heuristic evaluations.
    pub evaluated: u64,
    /// Attachment calls made (cache misses).
    pub attachment_calls: u64,
    /// Attachment answers served from the cache.
    pub cache_hits: u64,
    /// Successors queued on a bound with their attachment call deferred.
    pub deferred_calls: u64,
    /// Deferred entries popped, whose attachment call was then made (or served from the
    /// cache).
    pub resolved_calls: u64,
    /// Feasible alternatives over all attachment calls (cache misses): each a successor.
    pub alternatives: u64,
    /// The most feasible alternatives one call answered.
    pub max_alternatives: u64,
    /// `alternatives_per_call[n]`: how many calls answered `n` feasible alternatives.
    pub alternatives_per_call: Vec<u64>,
    /// Calls of [`crate::attachment::Attachment::evaluate_steps`] that answered stepwise,
    /// counting each call a shared family answer stands for (so the same with and without
    /// [`Options::family_steps`]).
    pub step_calls: u64,
    /// Shared answers of [`crate::attachment::Attachment::evaluate_step_family`] (ABI
    /// 1.4): each one call into the attachment standing for one `evaluate_steps` call per
    /// member of the family (counted in `step_calls`).
    pub family_calls: u64,
    /// The `evaluate_steps` answers the shared family answers stood for (counted in
    /// `step_calls` too): one per member of each.
    pub family_answers: u64,
    /// `steps_per_answer[n]`: how many stepwise answers (each counted in `step_calls`)
    /// offered `n` feasible next steps, in progress or finished; a member of a shared
    /// family answer offers the family's walks and its own finished steps. What
    /// `alternatives_per_call` is for whole answers.
    pub steps_per_answer: Vec<u64>,
    /// In-progress nodes of stepwise actions created (not counted in `generated`'s
    /// successors of whole actions, but in `generated`).
    pub in_progress_nodes: u64,
    /// Stored in-progress nodes closed because a new one dominates them (exact
    /// comparisons only).
    pub superseded: u64,
    /// In-progress nodes popped stale (reached over a node a cheaper path rewrote since)
    /// and not expanded: the rewritten node reaches them again.
    pub stale_steps: u64,
    /// Successors pruned because the attachment said infeasible.
    pub pruned_infeasible: u64,
    /// Successors pruned by attachment-state dominance.
    pub pruned_dominated: u64,
    /// Calls of [`crate::attachment::Attachment::dominates`] the search made (pruning
    /// new nodes and superseding stored in-progress ones).
    pub dominates_calls: u64,
    /// Stored nodes a new node was not compared with because their
    /// [`crate::attachment::DominanceBounds`] and its own ruled the pair out (each such
    /// pair would have been a `dominates` call answering no).
    pub ruled_out_by_bounds: u64,
    /// Dead ends recognised by the heuristic.
    pub dead_ends: u64,
    /// Estimated peak memory of the search space, bytes.
    pub memory_bytes: u64,
    /// Actions [`crate::solve`] removed from the plan as redundant
    /// ([`crate::plan_improvement`]).
    pub eliminated_actions: u64,
    /// Wall-clock time.
    pub time: Duration,
    /// When [`crate::solve`] kept searching after the first plan for one of a shorter
    /// schedule ([`crate::schedule_continuation`]): the time from the search's start to
    /// the first plan (`time` is then the whole search's).
    pub first_plan_time: Option<Duration>,
    /// With `first_plan_time`: the time from the search's start to the plan kept.
    pub kept_plan_time: Option<Duration>,
}

/// The result of a search.
#[derive(Debug, Clone)]
pub struct SearchResult {
    /// How it ended.
    pub outcome: Outcome,
    /// A proven lower bound on the optimal metric value (in the minimised sense: for a
    /// `maximize` metric, the bound on its negation), when one is known.
    pub bound: Option<f64>,
    /// Counters.
    pub stats: Stats,
    /// Name of the heuristic used.
    pub heuristic: &'static str,
    /// Heuristic value of the initial state (`None`: dead end).
    pub initial_h: Option<f64>,
}

/// A search that could not be carried out.
#[derive(Debug, thiserror::Error)]
pub enum SearchError {
    /// The attachment failed.
    #[error(transparent)]
    Attachment(#[from] AttachmentError),
    /// A step decreased the metric being minimised.
    #[error(
        "not supported: `{action}` lowers the metric being minimised by {amount} (negative action costs)"
    )]
    NegativeCost {
        /// The action.
        action: String,
        /// By how much.
        amount: f64,
    },
    /// A heuristic only the greedy searches take was asked of A* or weighted A*.
    #[error(
        "heuristic `{heuristic}` is for the greedy searches (gbfs, lazy-gbfs) only: it is not admissible, and its queues alternate on two heuristics, which A* and weighted A* do not"
    )]
    GreedyOnlyHeuristic {
        /// The heuristic.
        heuristic: &'static str,
    },
    /// The metric is undefined in the initial state.
    #[error("the metric is undefined in the initial state (a fluent it reads has no value)")]
    UndefinedMetric,
    /// The attachment answered NaN or an infinity for a feasible motion.
    #[error(
        "attachment `{attachment}` answered non-finite values {values:?} for `{action}` (an infeasible motion must be answered as infeasible)"
    )]
    NonFiniteAnswer {
        /// Attachment name.
        attachment: String,
        /// The action.
        action: String,
        /// The values received.
        values: Vec<f64>,
    },
    /// The attachment answered a step of a stepwise action wrongly.
    #[error(
        "attachment `{attachment}` answered `{action}` stepwise (evaluate_steps, or evaluate_step_family for its family) with {message}"
    )]
    BadStep {
        /// Attachment name.
        attachment: String,
        /// The action.
        action: String,
        /// What was wrong.
        message: String,
    },
    /// The attachment answered with the wrong number of values.
    #[error(
        "attachment `{attachment}` answered {got} values for `{action}`, expected {expected} (one per indirect fluent)"
    )]
    BadAnswer {
        /// Attachment name.
        attachment: String,
        /// The action.
        action: String,
        /// Values received.
        got: usize,
        /// Values expected.
        expected: usize,
    },
}

impl Stats {
    /// The median number of feasible alternatives per attachment call (the lower median;
    /// `None` without calls).
    pub fn median_alternatives(&self) -> Option<u64> {
        lower_median(&self.alternatives_per_call)
    }

    /// The median number of feasible next steps per stepwise answer (the lower median;
    /// `None` without stepwise answers).
    pub fn median_steps(&self) -> Option<u64> {
        lower_median(&self.steps_per_answer)
    }

    /// The most feasible next steps one stepwise answer offered (0 without any).
    pub fn max_steps(&self) -> u64 {
        self.steps_per_answer
            .iter()
            .rposition(|&count| count > 0)
            .map_or(0, |n| n as u64)
    }

    /// Count one stepwise answer offering `feasible` next steps.
    pub(super) fn count_steps(&mut self, feasible: usize) {
        if self.steps_per_answer.len() <= feasible {
            self.steps_per_answer.resize(feasible + 1, 0);
        }
        self.steps_per_answer[feasible] += 1;
    }
}

/// The lower median of a histogram (`histogram[n]`: how many samples were `n`).
fn lower_median(histogram: &[u64]) -> Option<u64> {
    let samples: u64 = histogram.iter().sum();
    let middle = samples.checked_sub(1)? / 2;
    let mut seen = 0;
    for (n, &count) in histogram.iter().enumerate() {
        seen += count;
        if seen > middle {
            return Some(n as u64);
        }
    }
    None
}

impl Options {
    fn heuristic_name(&self) -> &'static str {
        match self.heuristic {
            HeuristicKind::Blind => "blind",
            HeuristicKind::HMax => "hmax",
            HeuristicKind::LmCut => "lmcut",
            HeuristicKind::Ff => "ff",
            HeuristicKind::FfPlusOne => "ff-plus-one",
            HeuristicKind::Lama => "lama",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_step_histogram_gives_the_lower_median_and_the_most() {
        let mut stats = Stats::default();
        assert_eq!((stats.median_steps(), stats.max_steps()), (None, 0));
        for n in [3, 0, 7, 3] {
            stats.count_steps(n);
        }
        assert_eq!(stats.steps_per_answer, vec![1, 0, 0, 2, 0, 0, 0, 1]);
        assert_eq!((stats.median_steps(), stats.max_steps()), (Some(3), 7));
        stats.count_steps(0);
        stats.count_steps(0);
        assert_eq!(stats.median_steps(), Some(0), "lower median of 0 0 0 3 3 7");
    }
}
