//! The semantic-attachment interface (DESIGN.md §3).
//!
//! An attachment computes the values of *indirect* fluents (for the office domain
//! `external` and `bound`) when the planner applies an action whose effects read them.
//! The attachment is a pure function of its inputs: whatever it must remember between
//! calls (for a motion-cost plugin, the robot's belief) is an opaque [`AttachmentState`]
//! that the planner stores in each search node, hands back with each call, and receives,
//! new, with the answer. That is what makes the task-level optimum real: the answer for a
//! node never depends on the order in which the search happened to visit other nodes.

use std::sync::Arc;

/// Opaque state carried by the planner in every search node on behalf of an attachment.
///
/// The planner never looks inside; it compares states only through
/// [`Attachment::state_key`] and [`Attachment::dominates`].
pub type AttachmentState = Arc<[u8]>;

/// One request to an attachment: a grounded action about to be applied in a node.
#[derive(Debug, Clone, Copy)]
pub struct Call<'a> {
    /// Name of the grounded action, lower case as the domain declares it (`goto_region`).
    pub action: &'a str,
    /// The action's arguments (object names, lower case), in parameter order.
    pub args: &'a [&'a str],
    /// Arguments of the trigger fluent the action raised, e.g. `(triggered ?from ?to)`
    /// gives `["s", "c4"]`: the `from` and `to` of the motion request.
    pub trigger_args: &'a [&'a str],
    /// The attachment state of the node the action is applied in.
    pub state: &'a [u8],
    /// True when the planner asks only to guide its heuristic, not to build a plan step.
    /// (tmpnav's heuristics use [`Attachment::lower_bound`] instead, so the search sets it
    /// to false; it is kept for attachments shared with POPF-TIF-style planners.)
    pub is_heuristic: bool,
}

/// Waypoint of a motion plan: a pose and its covariance, for output and checking.
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoint {
    /// Mean pose `(x, y, θ)` in metres and radians.
    pub pose: [f64; 3],
    /// Row-major 3×3 covariance of the pose.
    pub covariance: [f64; 9],
    /// Identifier of the roadmap node (or other planner-specific vertex), if any.
    pub node: Option<u64>,
}

/// The motion plan behind an answer: what the robot would drive, with its beliefs.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MotionPlan {
    /// Which goal instantiation was chosen (for a roadmap plugin, e.g. `c4#2`).
    pub instantiation: String,
    /// Waypoints from the start of the motion to its goal, both included.
    pub waypoints: Vec<Waypoint>,
}

/// An attachment's answer for one [`Call`].
#[derive(Debug, Clone, PartialEq)]
pub struct Answer {
    /// False when no motion satisfies the action (e.g. the goal covariance bound η cannot
    /// be met from this state). The planner prunes only this successor.
    pub feasible: bool,
    /// Values of the indirect fluents, aligned with [`Attachment::indirect_fluents`].
    /// Ignored when `feasible` is false.
    pub values: Vec<f64>,
    /// The attachment state of the successor node.
    pub state: AttachmentState,
}

/// What the planner asks of [`Attachment::evaluate_alternatives`] besides the call.
///
/// The *weighted cost* of an alternative is `Σ_i cost_weights[i] · values[i]`: what taking
/// it adds to the metric through the indirect fluents.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// Weight of each indirect fluent in the action's cost, aligned with
    /// [`Attachment::indirect_fluents`]; empty when the action's cost is not a
    /// non-negative linear combination of them (then `floor` is 0, `ceiling` infinite).
    pub cost_weights: Vec<f64>,
    /// Alternatives of weighted cost below this may be left out (the planner has them).
    pub floor: f64,
    /// Alternatives of weighted cost above this may be left out.
    pub ceiling: f64,
    /// Whether every alternative must carry its motion plan (for output). It must not
    /// change which alternatives are returned, their order or their values (the plan output
    /// asks the search's call again with it, to show the alternative a plan took).
    pub want_motion_plans: bool,
}

impl Request {
    /// Every alternative, weighed by `cost_weights`, without motion plans.
    pub fn everything(cost_weights: Vec<f64>) -> Request {
        Request {
            cost_weights,
            floor: 0.0,
            ceiling: f64::INFINITY,
            want_motion_plans: false,
        }
    }

    /// `Σ_i cost_weights[i] · values[i]` (0 without weights).
    pub fn weighted_cost(&self, values: &[f64]) -> f64 {
        self.cost_weights
            .iter()
            .zip(values)
            .map(|(w, v)| w * v)
            .sum()
    }
}

/// One outcome of an action: the planner makes each feasible one a successor.
#[derive(Debug, Clone, PartialEq)]
pub struct Alternative {
    /// False when this outcome is not possible (it is skipped).
    pub feasible: bool,
    /// Values of the indirect fluents, aligned with [`Attachment::indirect_fluents`].
    pub values: Vec<f64>,
    /// The attachment state of the successor.
    pub state: AttachmentState,
    /// The motion of this outcome, when the request asked for motion plans and the
    /// attachment has one.
    pub motion_plan: Option<MotionPlan>,
}

/// Every outcome of one call (or those the request did not let the attachment leave out).
#[derive(Debug, Clone, PartialEq)]
pub struct Alternatives {
    /// The outcomes, in the attachment's order (a plan records one by its position).
    pub items: Vec<Alternative>,
    /// A lower bound on the weighted cost of every alternative left out; infinite when
    /// none was.
    pub omitted_bound: f64,
    /// True when nothing was left out.
    pub complete: bool,
}

impl Alternatives {
    /// One answer as the only alternative.
    pub fn single(answer: Answer, motion_plan: Option<MotionPlan>) -> Alternatives {
        Alternatives {
            items: vec![Alternative {
                feasible: answer.feasible,
                values: answer.values,
                state: answer.state,
                motion_plan,
            }],
            omitted_bound: f64::INFINITY,
            complete: true,
        }
    }
}

/// One step of an action the attachment plans stepwise ([`Attachment::evaluate_steps`],
/// ABI 1.2): either the action still in progress (for a navigation action: one roadmap
/// edge further), or its end.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// False when this step is not possible (it is skipped).
    pub feasible: bool,
    /// Values of the indirect fluents, aligned with [`Attachment::indirect_fluents`]:
    /// for a finished step what the action's effects read; in progress, what they would
    /// read so far (their weighted cost is the cost so far, which a step never lowers).
    pub values: Vec<f64>,
    /// The attachment state after the step: the successor's when finished, else the state
    /// the action continues from (the next call's `state`).
    pub state: AttachmentState,
    /// The motion of this step alone, when the request asked for motion plans (a finished
    /// step's names the goal instantiation and may have no waypoint beyond its start).
    pub motion_plan: Option<MotionPlan>,
    /// A lower bound on the weighted cost the action still adds after this step (0 when
    /// finished; ∞ where the action cannot end from there): admissible, the search's
    /// heuristic counts on it.
    pub remaining_bound: f64,
    /// Whether the action ends with this step.
    pub finished: bool,
}

/// The steps of several calls of one action from one state that differ only in their
/// arguments (the target), answered at once ([`Attachment::evaluate_step_family`], ABI
/// 1.4): what [`Attachment::evaluate_steps`] answers for each call, the steps in progress
/// (the same for every call) once.
///
/// Call `c`'s steps in progress are `walks` in order, with the remaining bound
/// [`StepFamily::bound`]`(c, w)` for walk `w` (the walks' own `remaining_bound` is not
/// read); its finished steps are [`StepFamily::finished_of`]`(c)`, in order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepFamily {
    /// The steps in progress (`finished` false), the same for every call.
    pub walks: Vec<Step>,
    /// The remaining bound of each walk under each call, row-major by call
    /// (`bounds[c * walks.len() + w]`), by the rules of [`Step::remaining_bound`].
    pub bounds: Vec<f64>,
    /// The finished steps of every call, call 0's first.
    pub finished: Vec<Step>,
    /// How many of `finished` belong to each call, in call order (one per call).
    pub finished_counts: Vec<usize>,
}

impl StepFamily {
    /// The remaining bound of walk `walk` under call `call` (∞ when out of range, which
    /// [`StepFamily::check`] refuses before the search reads it).
    pub fn bound(&self, call: usize, walk: usize) -> f64 {
        self.bounds
            .get(call * self.walks.len() + walk)
            .copied()
            .unwrap_or(f64::INFINITY)
    }

    /// The finished steps of call `call` (empty when out of range).
    pub fn finished_of(&self, call: usize) -> &[Step] {
        let start: usize = self.finished_counts.iter().take(call).sum();
        let n = self.finished_counts.get(call).copied().unwrap_or(0);
        self.finished.get(start..start + n).unwrap_or(&[])
    }

    /// Whether the lengths fit `calls` calls: one count per call, the counts summing to
    /// the finished steps, one bound per call and walk, every walk unfinished and every
    /// finished step finished. The error says which does not.
    pub fn check(&self, calls: usize) -> Result<(), String> {
        if self.finished_counts.len() != calls {
            return Err(format!(
                "{} finished counts for {calls} calls (one per call)",
                self.finished_counts.len()
            ));
        }
        let total = self
            .finished_counts
            .iter()
            .try_fold(0usize, |a, &n| a.checked_add(n));
        if total != Some(self.finished.len()) {
            return Err(format!(
                "finished counts summing to {} for {} finished steps",
                total.map_or("more than usize::MAX".to_owned(), |t| t.to_string()),
                self.finished.len()
            ));
        }
        if Some(self.bounds.len()) != calls.checked_mul(self.walks.len()) {
            return Err(format!(
                "{} remaining bounds for {calls} calls and {} steps in progress (one per call and step)",
                self.bounds.len(),
                self.walks.len()
            ));
        }
        if let Some(w) = self.walks.iter().position(|s| s.finished) {
            return Err(format!("step in progress {w} is marked finished"));
        }
        if let Some(f) = self.finished.iter().position(|s| !s.finished) {
            return Err(format!("finished step {f} is not marked finished"));
        }
        Ok(())
    }
}

/// The answer of [`Attachment::evaluate_step_family`]: one shared answer, or each call's
/// own.
#[derive(Debug, Clone, PartialEq)]
pub enum FamilySteps {
    /// One answer for every call (ABI 1.4's `evaluate_step_family`).
    Shared(StepFamily),
    /// Each call's [`Attachment::evaluate_steps`] answer, in call order (the default).
    PerCall(Vec<Option<Vec<Step>>>),
}

/// Numbers that bound [`Attachment::dominates`] from outside
/// ([`Attachment::dominance_bounds`], ABI 1.3): `lo` and `hi` have the same length `n`.
///
/// The promise: for two states `a` and `b` of equal [`Attachment::dominance_key`] whose
/// bounds have the same `n`, `dominates(a, b)` is `Some(true)` only if `a.lo[i] <=
/// b.hi[i]` for every `i < n`, and is `Some(false)` (never `None`, never an error)
/// whenever `a.lo[i] > b.hi[i]` for some `i`. The search rules such pairs out without
/// asking; no number is NaN.
#[derive(Debug, Clone, PartialEq)]
pub struct DominanceBounds {
    /// The state's lower numbers, compared with the other state's `hi` when asking
    /// whether this state dominates it.
    pub lo: Vec<f64>,
    /// The state's upper numbers, compared with the other state's `lo` when asking
    /// whether it dominates this state.
    pub hi: Vec<f64>,
}

impl DominanceBounds {
    /// Whether the bounds allow a state with bounds `self` to dominate one with bounds
    /// `other`: false only when both have the same length and `self.lo[i] > other.hi[i]`
    /// for some `i` (then `dominates` is `Some(false)` by the promise).
    pub fn may_dominate(&self, other: &DominanceBounds) -> bool {
        self.lo.len() != other.hi.len() || self.lo.iter().zip(&other.hi).all(|(l, h)| l <= h)
    }
}

// A plan records each step by its position among the steps of its kind (in progress, or
// finished) answered from its state: see `tmpnav_task::search::StepTaken`.

/// A failure inside an attachment. Distinct from an infeasible answer: an error is a
/// fault (a plugin bug, a bad parameter) and stops the planner with a report.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("attachment `{attachment}` failed in `{call}`: {message}")]
pub struct AttachmentError {
    /// Name of the attachment (for a plugin, the plugin's name).
    pub attachment: String,
    /// Which entry point failed (`evaluate`, `initial_state`, …).
    pub call: String,
    /// What went wrong, in the attachment's own words.
    pub message: String,
}

/// A semantic attachment: computes indirect fluents for the planner.
///
/// Contract the planner relies on:
/// - `evaluate` is a pure function of its [`Call`]: the same call always gives the same
///   answer. The planner caches answers by `(action, args, state_key(state))`.
/// - When [`Attachment::thread_safe`] is true, calls may arrive concurrently from
///   several threads; otherwise the planner serialises them.
pub trait Attachment: Send + Sync {
    /// Human-readable name used in messages.
    fn name(&self) -> &str;

    /// Names of the fluents the attachment writes (the POPF-TIF "indirect" variables),
    /// e.g. `["external", "bound"]`. Zero-argument fluents, lower case.
    fn indirect_fluents(&self) -> &[String];

    /// Name of the trigger fluent whose raising by an action says which motion is asked
    /// for, e.g. `triggered` for `(increase (triggered ?from ?to) 1)`.
    fn trigger_fluent(&self) -> &str;

    /// The attachment state of the initial search node.
    fn initial_state(&self) -> Result<AttachmentState, AttachmentError>;

    /// Answer one call.
    fn evaluate(&self, call: &Call<'_>) -> Result<Answer, AttachmentError>;

    /// A lower bound on each indirect fluent's value for the action with these trigger
    /// arguments from *any* state, aligned with [`Attachment::indirect_fluents`]; `None`
    /// when the attachment cannot bound it. Used by admissible heuristics, so it must never
    /// exceed a value `evaluate` can return.
    fn lower_bound(
        &self,
        _action: &str,
        _args: &[&str],
        _trigger_args: &[&str],
    ) -> Result<Option<Vec<f64>>, AttachmentError> {
        Ok(None)
    }

    /// Whether state `a` dominates state `b`: every continuation from `a` costs no more
    /// than the same continuation from `b`. `None` means "cannot tell" (no pruning).
    ///
    /// "Dominates" includes feasibility: an action sequence feasible from `b` must be
    /// feasible from `a`. The search drops a new node whose facts and fluents equal a stored
    /// node's, whose cost so far is no lower, whose [`Attachment::dominance_key`] is that
    /// node's, and whose attachment state that node's dominates; it answers the first `None`
    /// by switching dominance pruning off.
    fn dominates(&self, _a: &[u8], _b: &[u8]) -> Result<Option<bool>, AttachmentError> {
        Ok(None)
    }

    /// The class of states [`Attachment::dominates`] compares `state` with: `dominates(a,
    /// b)` may be `Some(true)` only when `a`'s key equals `b`'s, and the search asks it only
    /// then, so that a new node is compared with the stored nodes of its class (for the
    /// belief plugins: the roadmap node and arrival heading), not with every node of the
    /// same facts. By default empty: all states in one class.
    fn dominance_key(&self, _state: &[u8]) -> Result<Vec<u8>, AttachmentError> {
        Ok(Vec::new())
    }

    /// Numbers that bound [`Attachment::dominates`] from outside (ABI 1.3), so that the
    /// search rules out most pairs of stored states without asking `dominates`: see
    /// [`DominanceBounds`] for the promise, which must hold for every two states of equal
    /// [`Attachment::dominance_key`], in progress or finished. `None` (the default), or
    /// bounds of another length than the other state's: that pair is asked.
    fn dominance_bounds(&self, _state: &[u8]) -> Result<Option<DominanceBounds>, AttachmentError> {
        Ok(None)
    }

    /// A key identifying states that the attachment treats as equal, for duplicate
    /// detection and caching. By default the bytes of the state themselves.
    fn state_key(&self, state: &[u8]) -> Result<Vec<u8>, AttachmentError> {
        Ok(state.to_vec())
    }

    /// The motion plan behind the answer to `call`, for output. `None` when the
    /// attachment has no such plan to show.
    fn motion_plan(&self, _call: &Call<'_>) -> Result<Option<MotionPlan>, AttachmentError> {
        Ok(None)
    }

    /// Every outcome of `call`, for which the planner makes one successor each: the
    /// action is then a choice among the outcomes the attachment found, and the plan's
    /// optimum is over all of them. The same call and request must give the same
    /// alternatives in the same order (a plan records the one it takes by position). By
    /// default the one answer of [`Attachment::evaluate`], with the motion plan of
    /// [`Attachment::motion_plan`] when the request asks for motion plans.
    fn evaluate_alternatives(
        &self,
        call: &Call<'_>,
        request: &Request,
    ) -> Result<Alternatives, AttachmentError> {
        let answer = self.evaluate(call)?;
        let plan = if request.want_motion_plans && answer.feasible {
            self.motion_plan(call)?
        } else {
            None
        };
        Ok(Alternatives::single(answer, plan))
    }

    /// The next steps of `call`'s action (ABI 1.2), or `None` when the attachment does not
    /// plan this call stepwise (the planner then asks [`Attachment::evaluate_alternatives`]).
    ///
    /// `call.state` is the state the action starts from, or the state of an in-progress
    /// [`Step`] this attachment returned for a call of the same action from the same
    /// start: the planner shares a walk in progress among the operators of one action that
    /// were applicable where it started and differ only in their own trigger (the same
    /// walk towards every target), and among starts whose actions end alike (a walk towards
    /// c6 from s and from c4), so the steps in progress (their states and values) must not
    /// depend on the call's arguments: only which steps finish, their values, and the
    /// remaining bounds may (the planner checks that they agree). Whether an action is
    /// stepwise must not depend on the state. The planner
    /// makes every feasible step a search node: a finished one applies the action with the
    /// step's values; one in progress is a node whose only successors are the next steps
    /// of the same call, compared with other in-progress nodes of the same facts and
    /// action through [`Attachment::dominance_key`] and [`Attachment::dominates`]. An
    /// attachment that answers a call stepwise must answer every in-progress state of it
    /// stepwise, and the same call the same way, in the same order.
    fn evaluate_steps(
        &self,
        _call: &Call<'_>,
        _request: &Request,
    ) -> Result<Option<Vec<Step>>, AttachmentError> {
        Ok(None)
    }

    /// The steps of `calls` at once (ABI 1.4), each call with its request (`requests[c]`
    /// for `calls[c]`). The planner asks it only for calls of the same action and the same
    /// state (the calls of one walk's family, which differ in their target), each of which
    /// [`Attachment::evaluate_steps`] answered stepwise before. A
    /// [`FamilySteps::Shared`] answer must equal what `evaluate_steps` answers for each
    /// call (see [`StepFamily`]). By default each call's `evaluate_steps`
    /// ([`FamilySteps::PerCall`]), which the planner checks as it checks separate calls.
    fn evaluate_step_family(
        &self,
        calls: &[Call<'_>],
        requests: &[Request],
    ) -> Result<FamilySteps, AttachmentError> {
        steps_per_call(self, calls, requests)
    }

    /// Whether calls may be made concurrently from several threads.
    fn thread_safe(&self) -> bool {
        false
    }
}

/// Each call's [`Attachment::evaluate_steps`], as a [`FamilySteps::PerCall`] answer: what
/// [`Attachment::evaluate_step_family`] answers by default, and what an attachment that
/// cannot answer a family at once falls back to. One request per call; other lengths are
/// an error (pairing them off would drop calls silently).
pub fn steps_per_call<A: Attachment + ?Sized>(
    attachment: &A,
    calls: &[Call<'_>],
    requests: &[Request],
) -> Result<FamilySteps, AttachmentError> {
    if calls.len() != requests.len() {
        return Err(AttachmentError {
            attachment: attachment.name().to_owned(),
            call: "evaluate_step_family".to_owned(),
            message: format!(
                "the planner passed {} calls and {} requests (as many of each expected)",
                calls.len(),
                requests.len()
            ),
        });
    }
    calls
        .iter()
        .zip(requests)
        .map(|(call, request)| attachment.evaluate_steps(call, request))
        .collect::<Result<Vec<_>, _>>()
        .map(FamilySteps::PerCall)
}
