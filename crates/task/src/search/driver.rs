//! The search driver: sets the search up, pops nodes, checks the limits, and ends the
//! search with a plan, a proof of unsolvability or the limit that stopped it.

use super::FastMap;
use super::attachment_calls::AttachmentCalls;
use super::deferred_calls::{PENDING, Pending, deferrable_operators};
use super::heuristic_cache::HeuristicCache;
use super::open_list::{Key, OpenList};
use super::plan_extraction::{extract_plan, plan_minimised, time_weight};
use super::registry::{NO_PARENT, NODE_OVERHEAD, Node, Registry, open_bound};
use super::successors::SuccessorGenerator;
use super::{Limit, Options, Outcome, SearchError, SearchKind, SearchResult, Stats};
use crate::attachment::{Attachment, AttachmentState};
use crate::costs;
use crate::task::{EPSILON, OpId, Task};
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// The state of one search, shared by the driver and the expansion.
pub(super) struct Search<'a> {
    pub(super) task: &'a Task,
    pub(super) attachment: Option<&'a dyn Attachment>,
    pub(super) options: &'a Options,
    pub(super) calls: Option<AttachmentCalls<'a>>,
    /// Whether attachment calls of one expansion run on several threads.
    pub(super) parallel: bool,
    pub(super) use_dominance: bool,
    /// Dominance among the in-progress nodes of stepwise actions ([`super::stepwise`]).
    pub(super) use_step_dominance: bool,
    /// Per operator: whether the attachment plans it stepwise (`None`: not asked yet).
    pub(super) stepwise: Vec<Option<bool>>,
    /// Per operator: its end class, which decides the in-progress nodes it shares
    /// ([`super::stepwise::end_classes`]).
    pub(super) end_class: Vec<u32>,
    pub(super) use_preferred: bool,
    /// Deferred evaluation ([`SearchKind::LazyGreedy`]).
    pub(super) lazy: bool,
    /// Deferred attachment calls ([`Options::lazy_calls`], [`super::deferred_calls`]).
    pub(super) lazy_calls: bool,
    /// Per operator, the values that bound its deferred successors (`None`: never deferred).
    pub(super) deferrable: Vec<Option<Vec<f64>>>,
    /// The deferred operator applications, by pending index.
    pub(super) pending: Vec<Pending>,
    weight: f64,
    pub(super) successors: SuccessorGenerator,
    pub(super) h_cache: HeuristicCache,
    pub(super) registry: Registry,
    pub(super) open: OpenList,
    pub(super) stats: Stats,
    /// Estimated memory of the search space, bytes.
    pub(super) memory: u64,
    pub(super) incumbent: Option<usize>,
    pub(super) applicable: Vec<OpId>,
    pub(super) preferred_here: Vec<OpId>,
    /// LAMA's landmark count beside h_FF ([`super::landmark_guidance`]), when in use.
    pub(super) landmarks: Option<super::landmark_guidance::LandmarkGuidance>,
}

impl Search<'_> {
    /// The open-list priority of a node of cost `g` and heuristic value `h`.
    pub(super) fn priority(&self, g: f64, h: f64) -> (Key, Key) {
        match self.options.search {
            SearchKind::Greedy => (Key(h), Key(g)),
            SearchKind::LazyGreedy => (Key(h), Key(0.0)),
            _ => (Key(g + self.weight * h), Key(h)),
        }
    }

    /// Report a new incumbent to the hook (the replay is only paid for when one listens).
    pub(super) fn report(&self, id: usize) -> Result<(), SearchError> {
        if let Some(hook) = &self.options.on_plan {
            let plan = extract_plan(self.task, &self.registry.nodes, id)?;
            (hook.0)(&plan, &self.stats);
        }
        Ok(())
    }

    /// Which limit, if any, stops the search now.
    fn limit_reached(&self, started: Instant) -> Option<Limit> {
        let limits = &self.options.limits;
        if limits
            .stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
        {
            Some(Limit::Interrupted)
        } else if limits.max_nodes.is_some_and(|m| self.stats.expanded >= m)
            || limits
                .node_budget
                .as_ref()
                .is_some_and(|b| self.stats.expanded >= b.load(Ordering::Relaxed))
        {
            Some(Limit::Nodes)
        } else if limits.time_limit.is_some_and(|t| started.elapsed() >= t) {
            Some(Limit::Time)
        } else if limits.max_memory.is_some_and(|m| self.memory >= m) {
            Some(Limit::Memory)
        } else {
            None
        }
    }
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
    let heuristic = options
        .heuristic
        .build(options.heuristic.relax(task, &lower));
    let landmarks =
        super::landmark_guidance::LandmarkGuidance::new(task, options.heuristic, options.search)?;
    let admissible = heuristic.admissible();
    let use_preferred = options.search != SearchKind::AStar;
    let weight = match options.search {
        SearchKind::AStar => 1.0,
        SearchKind::WeightedAStar => options.weight.max(1.0),
        SearchKind::Greedy | SearchKind::LazyGreedy => 0.0,
    };
    let calls = attachment.map(|a| AttachmentCalls {
        attachment: a,
        cache: Mutex::new(FastMap::default()),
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
    let deferrable = match (attachment, options.lazy_calls) {
        (Some(a), true) => deferrable_operators(task, a)?,
        _ => Vec::new(),
    };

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

    let mut s = Search {
        task,
        attachment,
        options,
        calls,
        parallel,
        use_dominance: attachment.is_some(),
        use_step_dominance: attachment.is_some(),
        stepwise: vec![None; task.operators.len()],
        end_class: super::stepwise::end_classes(task),
        use_preferred,
        lazy: options.search == SearchKind::LazyGreedy,
        lazy_calls: options.lazy_calls && !deferrable.is_empty(),
        deferrable,
        pending: Vec::new(),
        weight,
        successors: SuccessorGenerator::new(task),
        h_cache: HeuristicCache::new(heuristic, use_preferred, attachment.is_some()),
        registry: Registry::new(attachment.is_some(), &task.init),
        open: OpenList::new(
            use_preferred,
            options
                .exploration
                .filter(|_| matches!(options.search, SearchKind::Greedy | SearchKind::LazyGreedy)),
        )
        .with_landmark_queues(landmarks.is_some()),
        stats: Stats::default(),
        memory: 0,
        incumbent: None,
        applicable: Vec::new(),
        preferred_here: Vec::new(),
        landmarks,
    };

    let init_h = s.h_cache.evaluate(&task.init, &mut s.stats);
    let heuristic_name = options.heuristic_name();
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
        return Ok(finish(Outcome::Unsolvable, None, s.stats));
    };
    s.memory += task.init.heap_bytes() as u64 + NODE_OVERHEAD + init_key.len() as u64;
    let init_bounds = s.bounds_of(&init_att, false)?;
    s.registry.insert(
        Node {
            att: init_att,
            att_key: init_key,
            parent: NO_PARENT,
            op: 0,
            g: 0.0,
            h: h0,
            h_known: true,
            time: 0.0,
            length: 0,
            duration: 0.0,
            indirect: None,
            alternative: None,
            dominance_key: init_dominance_key,
            open: true,
            progress: None,
            walk: None,
            generation: 0,
            parent_generation: 0,
            preferred: s.h_cache.take_preferred(),
        },
        &task.init,
        init_bounds.as_ref(),
    );
    let p0 = s.priority(0.0, h0);
    s.open.push_initial(p0);
    let proven_at_first_plan = admissible && options.search == SearchKind::AStar;
    let anytime = options.anytime && !proven_at_first_plan;
    // The best h a lazy search has popped: a lower one is progress, and boosts.
    let mut best_h = h0;
    if task.is_goal(&task.init) {
        s.incumbent = Some(0);
        s.report(0)?;
    }

    loop {
        if let Some(limit) = s.limit_reached(started) {
            s.stats.memory_bytes = s.memory;
            let bound =
                open_bound(&s.registry.nodes, &s.pending, admissible, s.incumbent).map(to_metric);
            let best = match s.incumbent {
                Some(i) => Some(extract_plan(task, &s.registry.nodes, i)?),
                None => None,
            };
            return Ok(finish(
                Outcome::LimitReached { limit, best },
                bound,
                s.stats,
            ));
        }

        let Some(id) = s.open.pop() else {
            s.stats.memory_bytes = s.memory;
            return Ok(match s.incumbent {
                Some(i) => {
                    // An anytime search ends here: every node left was bounded by the
                    // incumbent, so it is optimal. (Without anytime a generated goal is on
                    // open until it is expanded, so this is not reached.)
                    let plan = extract_plan(task, &s.registry.nodes, i)?;
                    let bound = plan_minimised(task, &plan);
                    finish(
                        Outcome::Solved {
                            plan,
                            optimal: anytime || proven_at_first_plan,
                        },
                        Some(bound),
                        s.stats,
                    )
                }
                None => finish(Outcome::Unsolvable, None, s.stats),
            });
        };
        if id & PENDING != 0 {
            let index = id & !PENDING;
            let p = &s.pending[index];
            if !p.open {
                continue;
            }
            if let (true, Some(best)) = (anytime, s.incumbent) {
                let h_admissible = if admissible { p.h } else { 0.0 };
                if p.g + h_admissible >= s.registry.nodes[best].g - 1e-9 {
                    s.pending[index].open = false;
                    continue;
                }
            }
            s.resolve(index)?;
            continue;
        }
        let nodes = &mut s.registry.nodes;
        if !nodes[id].open {
            continue;
        }
        nodes[id].open = false;
        if !nodes[id].h_known {
            let h = s.h_cache.evaluate(s.registry.view(id), &mut s.stats);
            let n = &mut s.registry.nodes[id];
            n.h_known = true;
            n.h = h.unwrap_or(f64::INFINITY);
            n.preferred = s.h_cache.take_preferred();
            let Some(h) = h else {
                s.stats.dead_ends += 1;
                continue;
            };
            let landmark_progress = s.landmark_progress(id);
            if h < best_h || landmark_progress {
                best_h = best_h.min(h);
                s.open.boost(super::PREFERRED_BOOST);
            }
        }
        let nodes = &mut s.registry.nodes;
        if let (true, Some(best)) = (anytime, s.incumbent) {
            let n = &nodes[id];
            let h_admissible = if admissible { n.h } else { 0.0 };
            if n.g + h_admissible >= nodes[best].g - 1e-9 {
                continue;
            }
        }
        if nodes[id].progress.is_some() {
            s.stats.expanded += 1;
            s.expand_progress(id)?;
            continue;
        }
        if task.is_goal(s.registry.view(id)) {
            if anytime {
                // The incumbent (generated no later than now) is at least as cheap.
                continue;
            }
            s.stats.memory_bytes = s.memory;
            let plan = extract_plan(task, &s.registry.nodes, id)?;
            let optimal = proven_at_first_plan;
            let bound = if optimal {
                Some(plan_minimised(task, &plan))
            } else {
                open_bound(&s.registry.nodes, &s.pending, admissible, Some(id))
                    .map(|b| to_metric(b).min(plan_minimised(task, &plan)))
            };
            return Ok(finish(Outcome::Solved { plan, optimal }, bound, s.stats));
        }
        s.stats.expanded += 1;
        s.expand(id)?;
    }
}
