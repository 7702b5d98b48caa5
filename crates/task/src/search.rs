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
//!
//! **Anytime.** With [`Options::anytime`] a search does not stop at its first plan: goal
//! nodes are kept as the incumbent and not expanded, and every node popped whose
//! `g + h_admissible` is not below the incumbent's g is dropped (action costs are
//! non-negative, so nothing beyond it can be cheaper). Each better plan is reported to
//! [`Options::on_plan`] as soon as it is generated. When the open list runs dry the
//! incumbent is optimal: every dropped node was bounded by it, was a dead end, or was
//! dominated. A limit or Ctrl-C returns the incumbent as the best plan so far. A* with an
//! admissible heuristic is optimal at its first plan, so there it changes nothing.

use crate::attachment::{Alternative, Attachment, AttachmentError, AttachmentState, Call};
use crate::costs;
use crate::heuristic::{Heuristic, HeuristicKind, RelaxedTask};
use crate::task::{EPSILON, LinearVar, Metric, OpId, Sense, State, Task};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};
use std::hash::{BuildHasher, RandomState};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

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
}

impl std::str::FromStr for SearchKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "astar" => Ok(SearchKind::AStar),
            "wastar" => Ok(SearchKind::WeightedAStar),
            "gbfs" => Ok(SearchKind::Greedy),
            other => Err(format!(
                "unknown search `{other}` (expected astar, wastar or gbfs)"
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
}

/// A plan with its cost.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The steps, in order; successive actions are [`EPSILON`] apart.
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
    /// Feasible alternatives over all attachment calls (cache misses): each a successor.
    pub alternatives: u64,
    /// The most feasible alternatives one call answered.
    pub max_alternatives: u64,
    /// `alternatives_per_call[n]`: how many calls answered `n` feasible alternatives.
    pub alternatives_per_call: Vec<u64>,
    /// Successors pruned because the attachment said infeasible.
    pub pruned_infeasible: u64,
    /// Successors pruned by attachment-state dominance.
    pub pruned_dominated: u64,
    /// Dead ends recognised by the heuristic.
    pub dead_ends: u64,
    /// Estimated peak memory of the search space, bytes.
    pub memory_bytes: u64,
    /// Wall-clock time.
    pub time: Duration,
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

struct Node {
    state: State,
    att: AttachmentState,
    att_key: Vec<u8>,
    parent: usize,
    op: OpId,
    g: f64,
    h: f64,
    time: f64,
    length: u32,
    duration: f64,
    indirect: Option<Vec<f64>>,
    alternative: Option<usize>,
    /// [`Attachment::dominance_key`] of `att` (empty while dominance pruning is off).
    dominance_key: Vec<u8>,
    open: bool,
}

#[derive(PartialEq)]
struct Key(f64);
impl Eq for Key {}
impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Key {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

type Entry = Reverse<(Key, Key, u64, usize)>;

const NO_PARENT: usize = usize::MAX;
const NODE_OVERHEAD: u64 = 160;

/// Attachment calls of one search, cached by (operator, state key).
///
/// An answer computed ahead by [`AttachmentCalls::prefetch`] is marked until its first
/// lookup, which is then not counted as a cache hit: the statistics (and so plan.json)
/// must not depend on the thread count.
struct AttachmentCalls<'a> {
    attachment: &'a dyn Attachment,
    cache: Mutex<HashMap<(OpId, Vec<u8>), CachedAnswer>>,
    arity: usize,
    /// Per operator, the weights of the indirect fluents in its cost (the request's).
    weights: Vec<Vec<f64>>,
}

/// Every alternative of one call, shared between the cache and the expansion.
type Outcomes = Arc<[Alternative]>;

/// A cached answer, and whether it was prefetched and not yet looked up.
struct CachedAnswer {
    outcomes: Outcomes,
    prefetched: bool,
}

impl AttachmentCalls<'_> {
    fn call(
        &self,
        task: &Task,
        op: OpId,
        state: &AttachmentState,
        key: &[u8],
        stats: &mut Stats,
    ) -> Result<Outcomes, SearchError> {
        let cache_key = (op, key.to_vec());
        if let Some(cached) = self.lock().get_mut(&cache_key) {
            if cached.prefetched {
                cached.prefetched = false;
            } else {
                stats.cache_hits += 1;
            }
            return Ok(cached.outcomes.clone());
        }
        let outcomes = self.evaluate(task, op, state)?;
        count_call(stats, &outcomes);
        self.lock().insert(
            cache_key,
            CachedAnswer {
                outcomes: outcomes.clone(),
                prefetched: false,
            },
        );
        Ok(outcomes)
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<(OpId, Vec<u8>), CachedAnswer>> {
        // A poisoned lock only means another thread panicked; the map itself is intact.
        self.cache.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn evaluate(
        &self,
        task: &Task,
        op_id: OpId,
        state: &AttachmentState,
    ) -> Result<Outcomes, SearchError> {
        let op = &task.operators[op_id];
        let args: Vec<&str> = op.args.iter().map(String::as_str).collect();
        let trigger_args: Vec<&str> = op
            .attachment_trigger
            .map(|t| task.fluents[t].args.iter().map(String::as_str).collect())
            .unwrap_or_default();
        let call = Call {
            action: &op.name,
            args: &args,
            trigger_args: &trigger_args,
            state,
            is_heuristic: false,
        };
        let outcomes =
            crate::outcomes::gather(self.attachment, &call, &self.weights[op_id], false)?;
        for alternative in outcomes.iter().filter(|a| a.feasible) {
            if alternative.values.iter().any(|v| !v.is_finite()) {
                return Err(SearchError::NonFiniteAnswer {
                    attachment: self.attachment.name().to_owned(),
                    action: op.display_name(),
                    values: alternative.values.clone(),
                });
            }
            if alternative.values.len() != self.arity {
                return Err(SearchError::BadAnswer {
                    attachment: self.attachment.name().to_owned(),
                    action: op.display_name(),
                    got: alternative.values.len(),
                    expected: self.arity,
                });
            }
        }
        Ok(Arc::from(outcomes))
    }

    /// Fill the cache for `ops` from `state`, on several threads.
    fn prefetch(
        &self,
        task: &Task,
        ops: &[OpId],
        state: &AttachmentState,
        key: &[u8],
        threads: usize,
        stats: &mut Stats,
    ) -> Result<(), SearchError> {
        let missing: Vec<OpId> = {
            let cache = self.lock();
            ops.iter()
                .copied()
                .filter(|&op| !cache.contains_key(&(op, key.to_vec())))
                .collect()
        };
        if missing.len() < 2 {
            return Ok(());
        }
        // The first two calls run here. A plugin may answer every operator of a state from
        // one computation (the belief plugins search once per start belief), so the first
        // call can be slow and the rest instant; when the second call is quicker than
        // starting a thread, the rest run here too. Only the schedule changes, never an
        // answer or a count.
        let mut done = Vec::with_capacity(missing.len());
        for &op in missing.iter().take(2) {
            let clock = Instant::now();
            done.push((op, self.evaluate(task, op, state)?));
            if done.len() == 2 && clock.elapsed() < WORTH_A_THREAD {
                for &op in &missing[2..] {
                    done.push((op, self.evaluate(task, op, state)?));
                }
            }
        }
        let rest = &missing[done.len()..];
        let chunk = rest.len().div_ceil(threads.max(1)).max(1);
        let mut results: Vec<Result<Vec<(OpId, Outcomes)>, SearchError>> = vec![Ok(done)];
        results.extend(std::thread::scope(|s| {
            let handles: Vec<_> = rest
                .chunks(chunk)
                .map(|part| {
                    s.spawn(move || {
                        part.iter()
                            .map(|&op| Ok((op, self.evaluate(task, op, state)?)))
                            .collect::<Result<Vec<_>, SearchError>>()
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join().unwrap_or_else(|_| {
                        Err(SearchError::Attachment(AttachmentError {
                            attachment: self.attachment.name().to_owned(),
                            call: "evaluate".to_owned(),
                            message: "panicked".to_owned(),
                        }))
                    })
                })
                .collect::<Vec<_>>()
        }));
        let mut cache = self.lock();
        for r in results {
            for (op, outcomes) in r? {
                count_call(stats, &outcomes);
                cache.insert(
                    (op, key.to_vec()),
                    CachedAnswer {
                        outcomes,
                        prefetched: true,
                    },
                );
            }
        }
        Ok(())
    }
}

/// Count one attachment call (a cache miss) and its feasible alternatives.
fn count_call(stats: &mut Stats, outcomes: &[Alternative]) {
    stats.attachment_calls += 1;
    let feasible = outcomes.iter().filter(|a| a.feasible).count();
    stats.alternatives += feasible as u64;
    stats.max_alternatives = stats.max_alternatives.max(feasible as u64);
    if stats.alternatives_per_call.len() <= feasible {
        stats.alternatives_per_call.resize(feasible + 1, 0);
    }
    stats.alternatives_per_call[feasible] += 1;
}

impl Stats {
    /// The median number of feasible alternatives per attachment call (the lower median;
    /// `None` without calls).
    pub fn median_alternatives(&self) -> Option<u64> {
        let calls: u64 = self.alternatives_per_call.iter().sum();
        let middle = calls.checked_sub(1)? / 2;
        let mut seen = 0;
        for (n, &count) in self.alternatives_per_call.iter().enumerate() {
            seen += count;
            if seen > middle {
                return Some(n as u64);
            }
        }
        None
    }
}

/// A plugin call quicker than this is not worth a thread of its own (spawning and joining
/// one costs tens of microseconds).
const WORTH_A_THREAD: Duration = Duration::from_micros(200);

/// Finds the operators whose start conditions hold without testing every operator: each
/// operator is filed under one fact its start condition needs (a conjunct), and only the
/// operators filed under facts of the state, and those needing no fact, are tested.
struct SuccessorGenerator {
    by_fact: Vec<Vec<OpId>>,
    always: Vec<OpId>,
}

impl SuccessorGenerator {
    fn new(task: &Task) -> Self {
        let mut by_fact = vec![Vec::new(); task.facts.len()];
        let mut always = Vec::new();
        for (id, op) in task.operators.iter().enumerate() {
            let mut needed = Vec::new();
            op.pre_start.relaxed_facts(&mut needed);
            match needed.first() {
                Some(&f) => by_fact[f].push(id),
                None => always.push(id),
            }
        }
        SuccessorGenerator { by_fact, always }
    }

    fn applicable(&self, task: &Task, state: &State, out: &mut Vec<OpId>) {
        out.clear();
        out.extend_from_slice(&self.always);
        for f in state.facts() {
            out.extend_from_slice(&self.by_fact[f]);
        }
        // Operator order decides ties between equal successors: keep it the task's order.
        out.sort_unstable();
        out.retain(|&o| task.operators[o].pre_start.holds(state, 0.0));
    }
}

/// Heuristic values (and preferred operators) by state (facts and fluents; numeric flags
/// enter the relaxation), shared by nodes that differ only in their attachment state.
struct HeuristicCache<'h> {
    heuristic: &'h mut dyn Heuristic,
    cache: HashMap<State, (Option<f64>, Vec<OpId>)>,
    use_preferred: bool,
}

impl HeuristicCache<'_> {
    fn evaluate(&mut self, state: &State, stats: &mut Stats) -> Option<f64> {
        if let Some((h, _)) = self.cache.get(state) {
            return *h;
        }
        stats.evaluated += 1;
        let mut preferred = Vec::new();
        let h = self.heuristic.evaluate(
            state,
            if self.use_preferred {
                Some(&mut preferred)
            } else {
                None
            },
        );
        self.cache.insert(state.clone(), (h, preferred));
        h
    }
}

fn node_hash(hasher: &RandomState, state: &State, key: &[u8]) -> u64 {
    hasher.hash_one((state, key))
}

/// The hash of a dominance class: the state (facts and fluents) and the dominance key,
/// so that finding a new node's class costs one lookup however many classes its facts
/// have.
fn core_hash(hasher: &RandomState, state: &State, dominance_key: &[u8]) -> u64 {
    hasher.hash_one((state, dominance_key))
}

/// The nodes of one state (facts and fluents) and one [`Attachment::dominance_key`], for
/// dominance tests: a representative node of that class, and every node of it with its
/// cost `g` when it was stored, in
/// order of that cost, so that a new node is compared only with those no costlier than
/// itself. (A node reopened at a lower cost keeps its old place: it is then compared a
/// little less often, which loses pruning, never soundness.)
struct DominanceGroup {
    representative: usize,
    by_cost: Vec<(f64, usize)>,
}

impl DominanceGroup {
    fn insert(&mut self, g: f64, id: usize) {
        let at = self.by_cost.partition_point(|&(other, _)| other <= g);
        self.by_cost.insert(at, (g, id));
    }

    /// The nodes stored with a cost of at most `g`.
    fn no_costlier_than(&self, g: f64) -> impl Iterator<Item = usize> + '_ {
        self.by_cost
            .iter()
            .take_while(move |&&(other, _)| other <= g)
            .map(|&(_, id)| id)
    }
}

/// The group of `state` and dominance key `key` among the groups of one state hash.
fn same_state<'g>(
    groups: &'g mut [DominanceGroup],
    nodes: &[Node],
    state: &State,
    key: &[u8],
) -> Option<&'g mut DominanceGroup> {
    groups.iter_mut().find(|g| {
        let n = &nodes[g.representative];
        n.state == *state && n.dominance_key == key
    })
}

/// Search `task` for a plan, calling `attachment` for the operators that read its
/// indirect fluents.
pub fn search(
    task: &Task,
    attachment: Option<&dyn Attachment>,
    options: &Options,
) -> Result<SearchResult, SearchError> {
    let started = Instant::now();
    let attachment = attachment.filter(|_| task.operators.iter().any(|o| o.calls_attachment));
    let lower = costs::lower_bounds(task, attachment)?;
    let mut heuristic: Box<dyn Heuristic> = options.heuristic.build(RelaxedTask::new(task, &lower));
    let admissible = heuristic.admissible();
    let use_preferred = options.search != SearchKind::AStar;
    let weight = match options.search {
        SearchKind::AStar => 1.0,
        SearchKind::WeightedAStar => options.weight.max(1.0),
        SearchKind::Greedy => 0.0,
    };
    let calls = attachment.map(|a| AttachmentCalls {
        attachment: a,
        cache: Mutex::new(HashMap::new()),
        arity: a.indirect_fluents().len(),
        weights: task
            .operators
            .iter()
            .map(|op| {
                if op.calls_attachment {
                    costs::indirect_weights(task, op)
                } else {
                    Vec::new()
                }
            })
            .collect(),
    });
    let parallel = attachment.is_some_and(|a| a.thread_safe()) && options.threads > 1;
    let mut use_dominance = attachment.is_some();

    let init_att: AttachmentState = match attachment {
        Some(a) => a.initial_state()?,
        None => Arc::from(Vec::new()),
    };
    let init_key = match attachment {
        Some(a) => a.state_key(&init_att)?,
        None => Vec::new(),
    };
    let init_dominance_key = match attachment {
        Some(a) => a.dominance_key(&init_att)?,
        None => Vec::new(),
    };
    let init_cost = task
        .metric_cost(&task.init, 0.0, 0)
        .ok_or(SearchError::UndefinedMetric)?;
    // g counts an ε gap after every action, the makespan none after the last one.
    let gap_weight = time_weight(task) * EPSILON;
    let to_metric = move |g: f64| init_cost + g - gap_weight.max(0.0);

    let mut stats = Stats::default();
    let mut nodes: Vec<Node> = Vec::new();
    let hasher = RandomState::new();
    let mut index: HashMap<u64, Vec<usize>> = HashMap::new();
    // Nodes grouped by exact state (facts and fluents) and dominance key, for dominance:
    // one lookup and equality test find the group, then only attachment states are
    // compared.
    let mut by_core: HashMap<u64, Vec<DominanceGroup>> = HashMap::new();
    let mut h_cache = HeuristicCache {
        heuristic: &mut *heuristic,
        cache: HashMap::new(),
        use_preferred,
    };
    let mut open: BinaryHeap<Entry> = BinaryHeap::new();
    let mut open_preferred: BinaryHeap<Entry> = BinaryHeap::new();
    let mut counter: u64 = 0;
    let mut memory: u64 = 0;
    let mut incumbent: Option<usize> = None;

    let init_h = h_cache.evaluate(&task.init, &mut stats);
    let heuristic_name = options.heuristic_name();
    let priority = |g: f64, h: f64| -> (Key, Key) {
        match options.search {
            SearchKind::Greedy => (Key(h), Key(g)),
            _ => (Key(g + weight * h), Key(h)),
        }
    };
    let finish = |outcome: Outcome, bound: Option<f64>, mut stats: Stats| {
        stats.time = started.elapsed();
        SearchResult {
            outcome,
            bound,
            stats,
            heuristic: heuristic_name,
            initial_h: init_h,
        }
    };
    let Some(h0) = init_h else {
        return Ok(finish(Outcome::Unsolvable, None, stats));
    };
    memory += task.init.heap_bytes() as u64 + NODE_OVERHEAD + init_key.len() as u64;
    nodes.push(Node {
        state: task.init.clone(),
        att: init_att,
        att_key: init_key,
        parent: NO_PARENT,
        op: 0,
        g: 0.0,
        h: h0,
        time: 0.0,
        length: 0,
        duration: 0.0,
        indirect: None,
        alternative: None,
        dominance_key: init_dominance_key,
        open: true,
    });
    let h0_hash = node_hash(&hasher, &nodes[0].state, &nodes[0].att_key);
    index.entry(h0_hash).or_default().push(0);
    by_core
        .entry(core_hash(&hasher, &nodes[0].state, &nodes[0].dominance_key))
        .or_default()
        .push(DominanceGroup {
            representative: 0,
            by_cost: vec![(0.0, 0)],
        });
    let (p0, s0) = priority(0.0, h0);
    open.push(Reverse((p0, s0, 0, 0)));
    let proven_at_first_plan = admissible && options.search == SearchKind::AStar;
    let anytime = options.anytime && !proven_at_first_plan;
    // Report a new incumbent to the hook (the replay is only paid for when one listens).
    let report = |nodes: &[Node], id: usize, stats: &Stats| -> Result<(), SearchError> {
        if let Some(hook) = &options.on_plan {
            let plan = extract_plan(task, nodes, id)?;
            (hook.0)(&plan, stats);
        }
        Ok(())
    };
    if task.is_goal(&task.init) {
        incumbent = Some(0);
        report(&nodes, 0, &stats)?;
    }

    let successors = SuccessorGenerator::new(task);
    let mut pick_preferred = false;
    let mut applicable: Vec<OpId> = Vec::new();
    let mut preferred_here: Vec<OpId> = Vec::new();
    loop {
        // Limits.
        let limit = if options
            .limits
            .stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
        {
            Some(Limit::Interrupted)
        } else if options
            .limits
            .max_nodes
            .is_some_and(|m| stats.expanded >= m)
        {
            Some(Limit::Nodes)
        } else if options
            .limits
            .time_limit
            .is_some_and(|t| started.elapsed() >= t)
        {
            Some(Limit::Time)
        } else if options.limits.max_memory.is_some_and(|m| memory >= m) {
            Some(Limit::Memory)
        } else {
            None
        };
        if let Some(limit) = limit {
            stats.memory_bytes = memory;
            let bound = open_bound(&nodes, admissible, incumbent).map(to_metric);
            let best = match incumbent {
                Some(i) => Some(extract_plan(task, &nodes, i)?),
                None => None,
            };
            return Ok(finish(Outcome::LimitReached { limit, best }, bound, stats));
        }

        // Pop.
        let from_preferred = use_preferred && pick_preferred && !open_preferred.is_empty();
        pick_preferred = !pick_preferred;
        let entry = if from_preferred {
            open_preferred.pop()
        } else {
            open.pop().or_else(|| open_preferred.pop())
        };
        let Some(Reverse((_, _, _, id))) = entry else {
            stats.memory_bytes = memory;
            return Ok(match incumbent {
                Some(i) => {
                    // An anytime search ends here: every node left was bounded by the
                    // incumbent, so it is optimal. (Without anytime a generated goal is on
                    // open until it is expanded, so this is not reached.)
                    let plan = extract_plan(task, &nodes, i)?;
                    let bound = plan_minimised(task, &plan);
                    finish(
                        Outcome::Solved {
                            plan,
                            optimal: anytime || proven_at_first_plan,
                        },
                        Some(bound),
                        stats,
                    )
                }
                None => finish(Outcome::Unsolvable, None, stats),
            });
        };
        if !nodes[id].open {
            continue;
        }
        nodes[id].open = false;
        if let (true, Some(best)) = (anytime, incumbent) {
            let n = &nodes[id];
            let h_admissible = if admissible { n.h } else { 0.0 };
            if n.g + h_admissible >= nodes[best].g - 1e-9 {
                continue;
            }
        }
        if task.is_goal(&nodes[id].state) {
            if anytime {
                // The incumbent (generated no later than now) is at least as cheap.
                continue;
            }
            stats.memory_bytes = memory;
            let plan = extract_plan(task, &nodes, id)?;
            let optimal = proven_at_first_plan;
            let bound = if optimal {
                Some(plan_minimised(task, &plan))
            } else {
                open_bound(&nodes, admissible, Some(id))
                    .map(|b| to_metric(b).min(plan_minimised(task, &plan)))
            };
            return Ok(finish(Outcome::Solved { plan, optimal }, bound, stats));
        }
        stats.expanded += 1;

        // Successors.
        let (parent_state, parent_att, parent_key, g, time, length) = {
            let n = &nodes[id];
            (
                n.state.clone(),
                n.att.clone(),
                n.att_key.clone(),
                n.g,
                n.time,
                n.length,
            )
        };
        successors.applicable(task, &parent_state, &mut applicable);
        preferred_here.clear();
        if let (true, Some((_, pref))) = (use_preferred, h_cache.cache.get(&parent_state)) {
            preferred_here.extend_from_slice(pref);
        }
        if let (Some(calls), true) = (&calls, parallel) {
            // Exactly the operators the loop below calls the attachment for (their start
            // half applies), so the calls and their counts do not depend on the threads.
            let needing: Vec<OpId> = applicable
                .iter()
                .copied()
                .filter(|&o| {
                    let op = &task.operators[o];
                    op.calls_attachment && task.apply_start(op, &parent_state).is_ok()
                })
                .collect();
            calls.prefetch(
                task,
                &needing,
                &parent_att,
                &parent_key,
                options.threads,
                &mut stats,
            )?;
        }
        for &op_id in &applicable {
            let op = &task.operators[op_id];
            let (mid, duration, start_cost) = match task.apply_start(op, &parent_state) {
                Ok(x) => x,
                Err(_) => continue,
            };
            // One successor per feasible alternative (one without an attachment call).
            let outcomes: Vec<(Option<usize>, Option<Vec<f64>>, AttachmentState)> =
                match (&calls, op.calls_attachment) {
                    (Some(calls), true) => {
                        let all = calls.call(task, op_id, &parent_att, &parent_key, &mut stats)?;
                        let feasible: Vec<_> = all
                            .iter()
                            .enumerate()
                            .filter(|(_, a)| a.feasible)
                            .map(|(i, a)| (Some(i), Some(a.values.clone()), a.state.clone()))
                            .collect();
                        stats.pruned_infeasible += (all.len() - feasible.len()) as u64;
                        if all.is_empty() {
                            stats.pruned_infeasible += 1;
                        }
                        feasible
                    }
                    _ => vec![(None, None, parent_att.clone())],
                };
            for (alternative, answer_values, child_att) in outcomes {
                let (child_state, end_cost) =
                    match task.apply_end(op, mid.clone(), duration, answer_values.as_deref()) {
                        Ok(x) => x,
                        Err(_) => continue,
                    };
                stats.generated += 1;
                let transition = crate::task::Transition {
                    state: child_state,
                    duration,
                    cost_terms: start_cost + end_cost,
                };
                let Some(step) = task.step_cost(&parent_state, time, length as usize, &transition)
                else {
                    continue;
                };
                if step < -1e-9 {
                    return Err(SearchError::NegativeCost {
                        action: op.display_name(),
                        amount: -step,
                    });
                }
                let child_g = g + step.max(0.0);
                let child_key = match (attachment, op.calls_attachment) {
                    (Some(a), true) => a.state_key(&child_att)?,
                    _ => parent_key.clone(),
                };
                // The dominance class, asked only for new attachment states and only while
                // dominance pruning is on.
                let child_class = match (attachment, op.calls_attachment && use_dominance) {
                    (Some(a), true) => a.dominance_key(&child_att)?,
                    _ if use_dominance => nodes[id].dominance_key.clone(),
                    _ => Vec::new(),
                };
                let child_state = transition.state;
                let hash = node_hash(&hasher, &child_state, &child_key);
                let existing = index.get(&hash).and_then(|ids| {
                    ids.iter()
                        .copied()
                        .find(|&i| nodes[i].state == child_state && nodes[i].att_key == child_key)
                });
                let child_time = time + duration + EPSILON;
                let is_preferred = use_preferred && preferred_here.contains(&op_id);
                let child_id = match existing {
                    Some(i) => {
                        if child_g >= nodes[i].g - 1e-12 || nodes[i].h.is_infinite() {
                            continue;
                        }
                        let n = &mut nodes[i];
                        n.g = child_g;
                        n.parent = id;
                        n.op = op_id;
                        n.time = child_time;
                        n.length = length + 1;
                        n.duration = duration;
                        n.indirect = answer_values;
                        n.alternative = alternative;
                        n.att = child_att;
                        n.open = true;
                        i
                    }
                    None => {
                        let core = core_hash(&hasher, &child_state, &child_class);
                        let group = by_core.get_mut(&core).and_then(|groups| {
                            same_state(groups, &nodes, &child_state, &child_class)
                        });
                        if let (true, Some(a), Some(group)) = (use_dominance, attachment, group) {
                            {
                                let mut dominated = false;
                                for m in group.no_costlier_than(child_g) {
                                    if nodes[m].g <= child_g {
                                        match a.dominates(&nodes[m].att, &child_att)? {
                                            Some(true) => {
                                                dominated = true;
                                                break;
                                            }
                                            Some(false) => {}
                                            None => {
                                                use_dominance = false;
                                                break;
                                            }
                                        }
                                    }
                                }
                                if dominated {
                                    stats.pruned_dominated += 1;
                                    continue;
                                }
                            }
                        }
                        let h = h_cache.evaluate(&child_state, &mut stats);
                        memory += child_state.heap_bytes() as u64
                            + NODE_OVERHEAD
                            + child_key.len() as u64
                            + child_att.len() as u64;
                        let new_id = nodes.len();
                        nodes.push(Node {
                            state: child_state,
                            att: child_att,
                            att_key: child_key,
                            parent: id,
                            op: op_id,
                            g: child_g,
                            h: h.unwrap_or(f64::INFINITY),
                            time: child_time,
                            length: length + 1,
                            duration,
                            indirect: answer_values,
                            alternative,
                            dominance_key: child_class,
                            open: h.is_some(),
                        });
                        index.entry(hash).or_default().push(new_id);
                        let groups = by_core.entry(core).or_default();
                        match same_state(
                            groups,
                            &nodes,
                            &nodes[new_id].state,
                            &nodes[new_id].dominance_key,
                        ) {
                            Some(group) => group.insert(child_g, new_id),
                            None => groups.push(DominanceGroup {
                                representative: new_id,
                                by_cost: vec![(child_g, new_id)],
                            }),
                        }
                        if h.is_none() {
                            stats.dead_ends += 1;
                            continue;
                        }
                        new_id
                    }
                };
                let n = &nodes[child_id];
                // The incumbent itself reaches here only when it was reopened more cheaply.
                if task.is_goal(&n.state)
                    && incumbent.is_none_or(|b| b == child_id || nodes[b].g > n.g)
                {
                    incumbent = Some(child_id);
                    report(&nodes, child_id, &stats)?;
                }
                counter += 1;
                let (p, s) = priority(n.g, n.h);
                // Later entries first among equals: depth-first among ties.
                open.push(Reverse((Key(p.0), Key(s.0), u64::MAX - counter, child_id)));
                if is_preferred {
                    open_preferred.push(Reverse((p, s, u64::MAX - counter, child_id)));
                }
                memory += 48;
            }
        }
    }
}

impl Options {
    fn heuristic_name(&self) -> &'static str {
        match self.heuristic {
            HeuristicKind::Blind => "blind",
            HeuristicKind::HMax => "hmax",
            HeuristicKind::LmCut => "lmcut",
            HeuristicKind::Ff => "ff",
        }
    }
}

/// The weight of `total-time` in the minimised metric (0 when it does not appear).
fn time_weight(task: &Task) -> f64 {
    match &task.metric {
        Metric::Expression { sense, expr } => {
            let sign = if *sense == Sense::Minimize { 1.0 } else { -1.0 };
            expr.linear()
                .map(|(_, terms)| {
                    terms
                        .iter()
                        .filter(|(v, _)| *v == LinearVar::TotalTime)
                        .map(|(_, w)| w * sign)
                        .sum()
                })
                .unwrap_or(0.0)
        }
        Metric::PlanLength => 0.0,
    }
}

/// A plan's metric in the minimised sense.
fn plan_minimised(task: &Task, plan: &Plan) -> f64 {
    match &task.metric {
        Metric::Expression {
            sense: Sense::Maximize,
            ..
        } => -plan.metric,
        _ => plan.metric,
    }
}

/// `min over open (g + h_admissible)`, and the incumbent's g: a lower bound on the optimum
/// in the minimised sense, without the initial metric value added.
fn open_bound(nodes: &[Node], admissible: bool, incumbent: Option<usize>) -> Option<f64> {
    let mut bound = f64::INFINITY;
    for n in nodes.iter().filter(|n| n.open) {
        bound = bound.min(n.g + if admissible { n.h } else { 0.0 });
    }
    if let Some(i) = incumbent {
        bound = bound.min(nodes[i].g);
    }
    bound.is_finite().then_some(bound)
}

/// `v` rounded to the 0.001 grid of plan files.
pub fn round_to_grid(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

/// Replay the path to `goal` and schedule it.
fn extract_plan(task: &Task, nodes: &[Node], goal: usize) -> Result<Plan, SearchError> {
    let mut chain = Vec::new();
    let mut i = goal;
    while nodes[i].parent != NO_PARENT {
        chain.push(i);
        i = nodes[i].parent;
    }
    chain.reverse();
    let mut steps = Vec::new();
    let mut t = 0.0;
    let mut state = task.init.clone();
    let mut cost_terms = 0.0;
    for &c in &chain {
        let n = &nodes[c];
        let parent = &nodes[n.parent];
        let op = &task.operators[n.op];
        let transition = task
            .apply(op, &state, n.indirect.as_deref())
            .map_err(|why| SearchError::NegativeCost {
                // Replaying what the search applied cannot fail; report it loudly if it does.
                action: format!("{} (replay failed: {why})", op.display_name()),
                amount: f64::NAN,
            })?;
        cost_terms += transition.cost_terms;
        state = transition.state;
        // The schedule lives on the 0.001 grid of the plan file, so that the times VAL
        // reads are the times we checked: durations are rounded to 3 decimals (VAL's
        // duration check has that tolerance) and each start is the previous end plus ε.
        let printed = round_to_grid(n.duration);
        steps.push(PlanStep {
            op: n.op,
            start: t,
            duration: printed,
            attachment_state: n.indirect.as_ref().map(|_| parent.att.clone()),
            indirect_values: n.indirect.clone(),
            alternative: n.alternative,
        });
        t = round_to_grid(t + printed + EPSILON);
    }
    let makespan = steps.last().map_or(0.0, |s| s.start + s.duration);
    let rest = task
        .metric_cost(&state, makespan, steps.len())
        .ok_or(SearchError::UndefinedMetric)?;
    let minimised = rest + cost_terms;
    let metric = match &task.metric {
        Metric::Expression {
            sense: Sense::Maximize,
            ..
        } => -minimised,
        _ => minimised,
    };
    Ok(Plan {
        steps,
        metric,
        makespan,
    })
}
