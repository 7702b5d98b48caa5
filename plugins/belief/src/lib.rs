//! The paper's four motion-cost configurations (DESIGN.md §4) as one motion-cost plugin,
//! generic over the configuration; `plugins/config1` … `plugins/config4` each export one.
//!
//! Owns: the plugin parameters over the scenario ([`params`]), the attachment state, i.e.
//! the belief at a roadmap node as bytes ([`state`]), and the motion planner behind every
//! call ([`engine`]): one roadmap per plugin instance, built at `create` and shared by every
//! call, and a thread-safe cache of searches keyed by the start belief. The searches, the
//! costs and the filters are `tmpnav-prm`'s and `tmpnav-ekf`'s; this crate only chooses
//! them and answers the ABI.
//!
//! | plugin | motion planner | `external` | feasible |
//! |---|---|---|---|
//! | config1 | roadmap search (`exact`: Dijkstra on length; `bfs`: the paper's BFS) | path length (m) | always |
//! | config2 | none | Euclidean distance, start mean to the nearest instantiation | always |
//! | config3 | roadmap search | Euclidean distance + `c_Σ` + `c_Σg` | `c_Σg ≤ η` |
//! | config4 | roadmap search | `c_Σ` + `c_Σg` | `c_Σg ≤ η` |
//!
//! `bound` is `c_Σg` (trace of Σ at the goal) of the chosen motion plan, for every
//! configuration. For config2 the plan is the straight line from the start mean to the
//! instantiation, walls ignored (config2 calls no motion planner); its covariance is the
//! step-by-step EKF along that line with the scenario's sensor, so `bound` is the honest
//! `c_Σg` of that straight drive. On an infeasible answer, `external` is 0 and `bound` holds
//! the least `c_Σg` any instantiation reached (∞ when none was reached), so a host can
//! say why.
//!
//! # Calls
//!
//! The trigger fluent is `triggered`, its two arguments `(from, to)` are region names;
//! the indirect fluents are `external` and `bound`. One search from a start belief answers
//! every region at once; `evaluate` and `motion_plan` read the cached answer for `to`.
//!
//! # Lower bounds (`lower_bound`), and why each is sound
//!
//! A call's start node is an instantiation of `from`, or the start node when `from` is a
//! region of kind `start` (the problem's initial `robot_in`; a start node inside any
//! region is one of its instantiations by construction of the roadmap). Call these the
//! sources of `from`.
//! - config1: the least roadmap path length (multi-source Dijkstra) from any source of
//!   `from` to any instantiation of `to`. Every plan either search returns is a walk on
//!   the roadmap from one source to one instantiation, whose length is at least that.
//! - config2: the least Euclidean distance between a source of `from` and an
//!   instantiation of `to`. The start mean of a config2 call is a source's position
//!   (means follow the nominal path) and its cost is exactly such a distance.
//! - config4, with maximum-likelihood observations: the cost floors of
//!   [`tmpnav_prm::CostFloors`]. Each edge's arrival covariance is at least what the edge
//!   gives from Σ = 0 on its own heading (the EKF's prediction and update are monotone in
//!   the Loewner order for the fixed linearisation points of maximum-likelihood readings,
//!   and the turn onto the edge only adds noise), so `c_Σ + c_Σg` of any walk is at least
//!   the sum of those floors' traces; the bound is the least such sum over walks from a
//!   source to an instantiation (a multi-source Dijkstra on the reversed roadmap), and 0
//!   when a source is itself an instantiation of `to`. With `search=exact` the floors
//!   also know the edge a belief arrived over ([`tmpnav_prm::CostFloors::with_history`]):
//!   the robot's trajectory runs on through every motion, so a call's start belief at a
//!   source other than the initial belief's node arrived over one of that node's incoming
//!   edges, after at least one edge, and the bound there is the least history floor over
//!   those edges ([`tmpnav_prm::CostFloors::from_sources_after`]); at the initial node, the
//!   per-node floor. With sampled readings: 0, since `c_Σ + c_Σg ≥ 0`.
//! - config3: the Euclidean minimum above plus config4's bound: the cost is the distance
//!   plus `c_Σ + c_Σg`, and a sum of two terms is at least the sum of their separate
//!   minima.
//! - `bound`: 0 for all (a trace is non-negative).
//!
//! # Alternatives (`evaluate_alternatives`, ABI 1.1)
//!
//! With `alternatives=cheapest` (the default of `search=bfs`) a navigation action has one
//! outcome, the cheapest feasible walk the search found. With `alternatives=pareto` (the
//! default of `search=exact`, configurations 3 and 4) it has one per walk of the target
//! region's Pareto front ([`tmpnav_prm::pareto_with`]): every feasible walk that no other
//! walk *dominates* (same goal node, no costlier, and a covariance no larger after the turn
//! onto every outgoing edge and without one), cheapest first, among the walks that cost
//! at most `pareto_ceiling` (default 2) times the action's cheapest walk: those are the
//! action's outcomes. One label search finds both the cheapest walk and the front (its
//! limit is `pareto_ceiling` times the cheapest found so far, which only falls:
//! [`tmpnav_prm::FrontCeiling`]). The host's `tmpnav_request.ceiling` can lower that
//! bound. A capped search warns on stderr, and its front is then the best found.
//!
//! # Steps (`evaluate_steps`, ABI 1.2; `alternatives=steps`, the default of `search=exact`)
//!
//! Configurations 3 and 4 answer a navigation action one roadmap edge at a time
//! ([`steps`]): from the action's start belief, or from an in-progress walk's state
//! ([`state::InProgress`]: the belief at the walk's node, its arrival edge, start node,
//! edges driven, cost and collision risk so far), one step per outgoing edge within the
//! collision budget (the walk one edge further, `external` = the cost so far), and, once
//! an edge was driven, at an instantiation of the target within η, the step that ends the
//! action (`external` = the walk's cost with its terminal term, `bound` = trace(Σ)). The
//! task search makes every step a node, so it runs the motion search itself: one open list
//! for every action and start belief, with duplicate detection and dominance across them,
//! where the per-action searches ran one label search per task state and action. A host
//! older than ABI 1.2 never asks for steps and gets the Pareto alternatives instead.
//!
//! A host of ABI 1.4 asks the steps of a walk shared by several targets (the calls of one
//! action from one state) in one `evaluate_step_family` call ([`steps::family`]): the
//! moves and the walks on are computed once, and per target its finished step and each
//! walk's remaining bound; the same answers as [`steps::steps`] target by target (written
//! apart; `tests/family.rs` compares them bit for bit).
//!
//! In-progress states compare (`dominates`) when they are at the same node (and walk
//! start, for configuration 3 whose terminal term reads it), with a risk so far no larger,
//! and `Σ_a ⪯ (1 + ε)·Σ_b`, after the turn onto every outgoing edge when they arrived
//! over different edges ([`tmpnav_prm::CostFloors::arrivals_dominate`], the exact search's
//! rule); `tmpnav plan` gives the task search the same ε as its cost slack for these nodes
//! (`g_a ≤ (1 + ε)·g_b`, `tmpnav_task::search::Options::step_slack`) and tells the plugin
//! so (reserved `tmpnav.step_slack`): the covariance comparison relaxes by no more than
//! the host's slack, so a host that compares exactly (`tmpnav solve`, say) gets exact
//! dominance and may claim its optimum. Under a collision budget the risk so far of the
//! dominating walk may then exceed the other's by at most `risk_slack` δ (default 1e-4;
//! exactly, δ = 0, when the covariances compare exactly). Their state keys
//! leave out the cost so far (the planner's g), the arrival edge and the edge count (which
//! only tighten the remaining bound), so equal walks merge.
//!
//! **Theorem (steps).** With maximum-likelihood observations and no capped search (steps
//! have no label cap; the task search's own limits apply), A* over the steps with an
//! admissible task heuristic returns, at ε = 0, a plan of least cost among all plans whose
//! navigation actions take any walk of at least one edge on the roadmap that ends within η
//! (and, with a collision budget, whose every action's summed edge risk is within it); at
//! ε > 0, one within `(1 + ε)^H` of the optimum among plans whose walks end within
//! `η / (1 + ε)^H` and, with a collision budget `B`, keep within `B − H·δ` when the risk
//! model reads every covariance inflated by a further `(1 + ε)^H`
//! (`planner.risk_inflation`), `H` that reference plan's roadmap edges. The plan returned
//! is itself within η and the budget at the model's own inflation: only what it is
//! compared with is the stricter problem. At ε > 0 the search is not complete when no
//! such reference exists: it may run out of nodes although plans exist (a kept walk may
//! end above η, or exceed the budget, where a pruned one would not), which `tmpnav plan`
//! reports as proving nothing.
//! *Proof.* (1) The steps from a state are exactly the moves of the exact search's labels,
//! so the plans of the stepwise task are the task's plans with one such walk per
//! navigation action, at the cost the per-action searches give it. (2) An in-progress
//! node's g is its prefix's cost without the action's end terms, which are non-negative,
//! and its remaining bound is a start-independent cost floor
//! ([`tmpnav_prm::CostFloors::to_go_after`], 0 at an instantiation), admissible; the task
//! search's argument (`tmpnav_task`'s `stepwise.rs`) then keeps A*'s invariant. (3) A
//! pruned in-progress node `b` has a kept `a` of the same facts and action at the same
//! node: by the EKF's monotonicity in the Loewner order (part (1) of the dominance theorem
//! below), every continuation of `b`'s walk and of the plan after it is available from `a`
//! (after the turn onto its first edge, or ending here), feasible when it is from `b` (η
//! and the risks are monotone in Σ; `a`'s risk so far is no larger), at no greater cost
//! when ε = 0. With ε > 0 each pruning costs at most the factor `1 + ε` in g and in Σ,
//! once per step of the reference plan `P*` (the argument of `tmpnav_prm`'s exact search,
//! part (ii)): the walk kept for its `j`-th step has `Σ ⪯ κ_j·Σ*_j`, `κ_j = (1 + ε)^j`.
//! Under a collision budget a representative's risk could exceed the budget where the
//! pruned walk's did not (the risk is not subhomogeneous in Σ), which is why the
//! reference is priced at inflated covariances: the kept walk's risk so far is at most
//! `P*`'s prefix risk with every covariance inflated by `κ_j`, plus `δ` per pruning. By
//! induction: a pruning keeps a risk at most `δ` larger and multiplies `κ` by `1 + ε`; an
//! edge driven from the kept walk adds its risk from `Σ ⪯ κ_j·Σ*`, which is at most the risk
//! from `κ_j·Σ*` (monotone in Σ), which is at most the edge's risk with every step
//! covariance of `P*` inflated by `κ_j`, since for `κ ≥ 1` the prediction and update of
//! `κ·Σ` stay below `κ` times those of `Σ` (`F κΣ Fᵀ + R ⪯ κ(FΣFᵀ + R)` as `R ⪰ 0`, and
//! `((κΣ)⁻¹ + M)⁻¹ ⪯ κ(Σ⁻¹ + M)⁻¹` as `(κΣ)⁻¹ + M ⪰ κ⁻¹(Σ⁻¹ + M)`), and the risk grows
//! with the inflation. So when `P*` keeps `B − H·δ` at inflation `κ_H` (at most one pruning
//! per step), every walk kept for it keeps `B` at the model's own, and the bound follows as
//! without a budget. (4) Completed states compare as the dominance theorem below says; with
//! steps
//! every walk of every later action is available from either state, so its part (2) needs
//! no Pareto front. ∎
//!
//! # Dominance (`dominates`, `dominance_key`), and why it is sound where it is given
//!
//! `a` dominates `b` means every continuation from `a` is feasible when it is from `b`
//! and costs no more. The dominance key of a state is its node and mean (position and
//! heading): states of different keys are never compared.
//! - config1 and config2: `a` and `b` at the same node with the same mean. Neither the
//!   cost (a length, or a distance from the mean) nor feasibility (always) depends on Σ,
//!   and the searches choose the same plans from the same node. (config1 with a collision
//!   budget: none, the walk then depends on Σ.)
//! - config3 and config4, maximum-likelihood observations, `dominance=1`: same node, same
//!   mean and `Σ_a ⪯ Σ_b` (Loewner order).
//!
//!   **Theorem (sound with Pareto alternatives).** With `alternatives=pareto`,
//!   `pareto_ceiling=inf`, ε = 0, no collision budget and no capped search, if the task
//!   states `A` and `B` have equal
//!   facts and fluents, `g_A ≤ g_B`, and attachment states `a`, `b` as above, then for
//!   every plan suffix from `B` there is one from `A` that is applicable, feasible and no
//!   costlier. *Proof.* (1) For a fixed walk, the EKF's prediction `Σ ↦ FΣFᵀ + Q`, an
//!   additive turn and the update `Σ ↦ (Σ⁻¹ + HᵀR⁻¹H)⁻¹` are monotone in the Loewner order
//!   for fixed Jacobians, and with maximum-likelihood readings the Jacobians depend on the
//!   walk and the start mean only, not on Σ; so from `a` every covariance along the walk
//!   is `⪯` the one from `b`, and the costs (`c_Σ`, `c_Σg`, distances) and η's test are
//!   monotone in Σ: the walk is feasible from `a` when it is from `b`, and costs no more.
//!   The set of walks from a node does not depend on the belief. (2) Take the suffix's
//!   first navigation action, taken from `b` with walk `w`. By (1), `w` from `a` is a
//!   feasible walk to the same region, and by [`tmpnav_prm::pareto_with`]'s guarantee some
//!   walk `w'` of `a`'s front ends at the same node, costs no more than `w` from `a`, and
//!   leaves a covariance no larger after every turn. The successor through `w'` has equal
//!   facts (the action's effects do not depend on the walk), no larger g, and an
//!   attachment state that dominates `b`'s successor for every continuation (its only
//!   difference, the arrival heading, enters the future through the turn onto the next
//!   edge, which was compared). Actions without a call keep the attachment state.
//!   Induction over the suffix ends the proof. ∎
//!
//!   With ε > 0 the fronts cover every walk within `(1 + ε)^h` in cost and covariance,
//!   so the argument gives a plan within `(1 + ε)^H` of the optimum, `H` the optimal
//!   plan's roadmap edges, among plans whose walks end within `η / (1 + ε)^H`; with a
//!   collision budget the exact search's risk allowance lets a label dominate a riskier
//!   one, and nothing is proven. With a finite `pareto_ceiling` κ the same proof runs
//!   over the plans whose every walk costs at most κ times its action's cheapest walk
//!   (the outcomes offered), so A*'s optimum is over those. `tmpnav plan` reports
//!   `optimal` only in the case of the theorem, and says what is proven otherwise.
//!
//!   **With one alternative per action** (`alternatives=cheapest`, e.g. `search=bfs`) the
//!   same rule is only proven for the *next* action, and is a heuristic: from `a` the
//!   action may choose another instantiation than from `b` (a's cheapest walk to c4 ends
//!   at c4#1 with goal trace 0.95, b's, whose copy of that walk ends above η, at c4#3 past
//!   the printer with trace 0.3), and the next action can be far cheaper from b's choice,
//!   so pruning b loses the optimum. `tmpnav plan` then reports `solved`. With
//!   `dominance=0` the task search keeps every distinct belief and A* is optimal among
//!   plans whose navigation actions take this plugin's answer, at a high price (office
//!   c = 2, d = 1: 74k states, 32 s, against 1.4k and 1.4 s); with sampled observations
//!   the mean depends on Σ through the Kalman gain, so no dominance is offered at all.

mod dominance;
pub mod engine;
pub mod params;
pub mod state;
pub mod steps;

use std::ffi::CStr;
use std::marker::PhantomData;

use tmpnav_abi::{
    Alternative, Alternatives, Answer, Call, DominanceBounds, MotionCostPlugin, MotionPlan,
    Request, Step, StepFamily, Waypoint,
};
use tmpnav_world::Observations;

pub use engine::{Engine, EngineStats, Motion, NoMotion};
pub use params::{AlternativesMode, Params, SearchMode};
pub use state::BeliefState;
use state::{InProgress, PLACE_LEN, STATE_LEN, STEP_STATE_LEN, layout};

/// Which of the paper's four cost configurations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CostKind {
    /// config1: path length on the roadmap.
    PathLength,
    /// config2: Euclidean distance, no motion planning.
    StraightLine,
    /// config3: Euclidean distance + `c_Σ` + `c_Σg`, feasible iff `c_Σg ≤ η`.
    DistanceAndUncertainty,
    /// config4: `c_Σ` + `c_Σg`, feasible iff `c_Σg ≤ η`.
    Uncertainty,
}

impl CostKind {
    /// The plugin name of the configuration.
    pub fn name(self) -> &'static str {
        match self {
            CostKind::PathLength => "config1",
            CostKind::StraightLine => "config2",
            CostKind::DistanceAndUncertainty => "config3",
            CostKind::Uncertainty => "config4",
        }
    }
}

/// A configuration as a type, so that each cdylib exports its own plugin table.
pub trait Configuration: 'static {
    /// Plugin name.
    const NAME: &'static CStr;
    /// Plugin version.
    const VERSION: &'static CStr;
    /// One-line description.
    const DESCRIPTION: &'static CStr;
    /// The configuration.
    const KIND: CostKind;
}

/// The indirect fluents every configuration writes.
pub const INDIRECT_FLUENTS: [&str; 2] = ["external", "bound"];
/// The trigger fluent.
pub const TRIGGER_FLUENT: &str = "triggered";

/// The plugin for configuration `C`.
pub struct BeliefPlugin<C> {
    /// The motion planner (public so that tests and benchmarks can read its counters).
    pub engine: Engine,
    configuration: PhantomData<fn() -> C>,
}

impl<C: Configuration> BeliefPlugin<C> {
    /// Builds the plugin as `create` would.
    pub fn new(params: &[(&str, &str)], scenario: &str) -> Result<Self, String> {
        Ok(BeliefPlugin {
            engine: Engine::new(C::KIND, params, scenario)?,
            configuration: PhantomData,
        })
    }

    /// The start belief and the target region of a navigation call.
    fn call_target(&self, call: &Call<'_>) -> Result<(BeliefState, usize), String> {
        let to = self.target(call)?;
        let start = BeliefState::decode(call.state, self.engine.roadmap.nodes.len())?;
        Ok((start, to))
    }

    /// The target region of a navigation call (its trigger's second argument).
    fn target(&self, call: &Call<'_>) -> Result<usize, String> {
        let [_, to] = call.trigger_args else {
            return Err(format!(
                "`{}`: the trigger fluent must have two arguments (from, to), got {}",
                call.action,
                call.trigger_args.len()
            ));
        };
        self.engine.region(to)
    }

    /// The cheapest motion of a navigation call.
    fn motion(&self, call: &Call<'_>) -> Result<Result<Motion, NoMotion>, String> {
        let (start, to) = self.call_target(call)?;
        self.engine.answer(&start, to)
    }

    /// Whether the motion searches carry a collision budget.
    fn budgeted(&self) -> bool {
        engine::collision_budget(C::KIND, &self.engine.params).is_finite()
    }

    /// Whether configurations 3 and 4 claim dominance: only with maximum-likelihood
    /// observations and `dominance=1` (see the crate docs).
    fn dominance_applies(&self) -> bool {
        self.engine.params.dominance && self.engine.params.planner.observations == Observations::Ml
    }
}

impl<C: Configuration> MotionCostPlugin for BeliefPlugin<C> {
    const NAME: &'static CStr = C::NAME;
    const VERSION: &'static CStr = C::VERSION;
    const DESCRIPTION: &'static CStr = C::DESCRIPTION;

    fn create(params: &[(&str, &str)], scenario: &str) -> Result<Self, String> {
        Self::new(params, scenario)
    }

    fn indirect_fluents(&self) -> Vec<String> {
        INDIRECT_FLUENTS.iter().map(|s| (*s).to_owned()).collect()
    }

    fn trigger_fluent(&self) -> String {
        TRIGGER_FLUENT.to_owned()
    }

    fn initial_state(&self) -> Result<Vec<u8>, String> {
        Ok(self.engine.initial_state().encode())
    }

    fn evaluate(&self, call: &Call<'_>) -> Result<Answer, String> {
        let motion = self.motion(call)?;
        match &motion {
            Ok(m) => feasible_answer(m),
            Err(_) => Ok(infeasible_answer(&motion, call.state)),
        }
    }

    fn lower_bound(&self, call: &Call<'_>) -> Result<Option<Vec<f64>>, String> {
        let [from, to] = call.trigger_args else {
            return Ok(None);
        };
        let (from, to) = (self.engine.region(from)?, self.engine.region(to)?);
        let external = self.engine.lower_bound(from, to);
        // An unreachable pair is refused by the search anyway; report no bound rather
        // than an infinite value the host would reject.
        Ok(external.is_finite().then(|| vec![external, 0.0]))
    }

    fn dominates(&self, a: &[u8], b: &[u8]) -> Result<Option<bool>, String> {
        let n = self.engine.roadmap.nodes.len();
        if a.len() == STEP_STATE_LEN || b.len() == STEP_STATE_LEN {
            return self.walk_dominates(a, b);
        }
        // Most pairs a task search compares are at different places; the node and the mean
        // are the first bytes, so that is decided before decoding (unequal bytes can only
        // hide equal values as 0.0 against -0.0, and "no" is always a sound answer).
        // Only the node ids are checked on this path (a state of another roadmap is still
        // refused); the full decode, with its finiteness checks, is left to the states that
        // share a place.
        if a.len() == STATE_LEN && b.len() == STATE_LEN && a[..PLACE_LEN] != b[..PLACE_LEN] {
            BeliefState::check_node(a, n)?;
            BeliefState::check_node(b, n)?;
            return Ok(match C::KIND {
                CostKind::DistanceAndUncertainty | CostKind::Uncertainty
                    if !self.dominance_applies() =>
                {
                    None
                }
                CostKind::PathLength if self.budgeted() => None,
                _ => Some(false),
            });
        }
        let (a, b) = (BeliefState::decode(a, n)?, BeliefState::decode(b, n)?);
        let same_place = a.node == b.node && a.belief.mean == b.belief.mean;
        Ok(match C::KIND {
            // With a collision budget config1's walk depends on Σ (a riskier belief may
            // need a longer walk), so Σ would matter and no dominance is claimed.
            CostKind::PathLength if self.budgeted() => None,
            CostKind::PathLength | CostKind::StraightLine => Some(same_place),
            CostKind::DistanceAndUncertainty | CostKind::Uncertainty => {
                if !self.dominance_applies() {
                    None
                } else if !same_place {
                    Some(false)
                } else {
                    Some(tmpnav_prm::loewner_le(&a.belief.cov, &b.belief.cov, 0.0))
                }
            }
        })
    }

    fn dominance_key(&self, state: &[u8]) -> Result<Vec<u8>, String> {
        // The node and the mean (the first bytes of a state): `dominates` says yes only
        // for states that share them (in progress: and the walk's start, when the cost's
        // terminal term reads it).
        BeliefState::check_node(state, self.engine.roadmap.nodes.len())?;
        if state.len() == STEP_STATE_LEN {
            // A walk in progress compares with the walks at its node whatever edge they
            // arrived over (through the turns onto the node's edges).
            let mut key = state[layout::NODE].to_vec();
            key.push(1);
            if self.terminal_reads_start() {
                key.extend_from_slice(&state[layout::LEG_START]);
            }
            return Ok(key);
        }
        Ok(state[..PLACE_LEN].to_vec())
    }

    /// Numbers that bound [`Self::dominates`] from outside (module `dominance.rs`, which
    /// proves them): for a walk in progress its trace, risk and the quadratic forms
    /// `vᵀΣv` for `v = e_i` and `e_i ± e_j` (within the walk scale); for a finished state of
    /// configurations 3 and 4 with dominance on the same quadratic forms; none where `dominates` never says yes (configurations 1 and 2 say yes at
    /// every equal place) or cannot tell.
    fn dominance_bounds(&self, state: &[u8]) -> Result<Option<DominanceBounds>, String> {
        let road = &self.engine.roadmap;
        let (n, e) = (road.nodes.len(), road.edges.len());
        if state.len() == STEP_STATE_LEN {
            let walk = InProgress::decode(state, n, e)?;
            return Ok(Some(dominance::walk_bounds(
                state,
                &walk.at.belief.cov,
                self.walk_scale(),
                self.walk_risk_slack(),
            )));
        }
        let at = BeliefState::decode(state, n)?;
        Ok(match C::KIND {
            CostKind::DistanceAndUncertainty | CostKind::Uncertainty
                if self.dominance_applies() =>
            {
                Some(dominance::place_bounds(&at.belief.cov))
            }
            _ => None,
        })
    }

    fn state_key(&self, state: &[u8]) -> Result<Vec<u8>, String> {
        // An in-progress state's future depends on its belief, its walk's start when the
        // terminal term reads it, and its risk so far under a budget; not on its cost so
        // far (the planner's g) or its arrival edge and edge count (the remaining bound's
        // only), so those are left out and equal walks merge.
        if state.len() != STEP_STATE_LEN {
            return Ok(state.to_vec());
        }
        let mut key = state[..STATE_LEN].to_vec();
        key.push(1);
        if self.terminal_reads_start() {
            key.extend_from_slice(&state[layout::LEG_START]);
        }
        if self.budgeted() {
            key.extend_from_slice(&state[layout::RISK]);
        }
        Ok(key)
    }

    fn evaluate_steps(
        &self,
        call: &Call<'_>,
        request: &Request,
    ) -> Result<Option<Vec<Step>>, String> {
        if !self.stepwise() {
            return Ok(None);
        }
        let to = self.target(call)?;
        self.engine.steps(
            call.state,
            to,
            &request.cost_weights,
            request.want_motion_plans,
        )
    }

    const STEP_FAMILY: bool = true;

    fn evaluate_step_family(
        &self,
        calls: &[Call<'_>],
        requests: &[Request],
    ) -> Result<Option<StepFamily>, String> {
        if !self.stepwise() {
            return Ok(None);
        }
        let Some(first) = calls.first() else {
            return Ok(None);
        };
        if calls.len() != requests.len() {
            return Err(format!(
                "a step family of {} calls with {} requests",
                calls.len(),
                requests.len()
            ));
        }
        // One walk: the same action from the same state (what the host promises).
        if let Some(other) = calls
            .iter()
            .find(|c| c.state != first.state || c.action != first.action)
        {
            return Err(format!(
                "a step family whose calls differ in their action or state (`{}` and `{}`)",
                first.action, other.action
            ));
        }
        let plans = requests.iter().any(|r| r.want_motion_plans);
        let targets = calls
            .iter()
            .zip(requests)
            .map(|(call, request)| Ok((self.target(call)?, request.cost_weights.as_slice())))
            .collect::<Result<Vec<_>, String>>()?;
        self.engine.step_family(first.state, &targets, plans)
    }

    fn evaluate_alternatives(
        &self,
        call: &Call<'_>,
        request: &Request,
    ) -> Result<Alternatives, String> {
        if !self.pareto() {
            let answer = self.evaluate(call)?;
            let plan = if request.want_motion_plans && answer.feasible {
                self.motion_plan(call)?
            } else {
                None
            };
            return Ok(Alternatives::single(answer, plan));
        }
        let (start, to) = self.call_target(call)?;
        // The walks offered cost at most `pareto_ceiling` times the cheapest one (which the
        // front's own search finds); the host's ceiling, when it weighs `external` alone
        // (our domains), can lower that.
        let mut absolute = f64::INFINITY;
        if let [w, b] = request.cost_weights.as_slice()
            && *w > 0.0
            && *b == 0.0
            && request.ceiling.is_finite()
        {
            absolute = request.ceiling / w;
        }
        let ceiling = tmpnav_prm::FrontCeiling {
            relative: self.engine.params.pareto_ceiling,
            absolute,
        };
        let front = self.engine.front(&start, to, ceiling)?;
        let cheapest = match &front.cheapest {
            Ok(m) => m.clone(),
            Err(why) => {
                return Ok(Alternatives::single(
                    infeasible_answer(&Err(why.clone()), call.state),
                    None,
                ));
            }
        };
        let mut motions = front.motions.clone();
        // The cheapest walk is an alternative unless a front walk at its node is no
        // costlier with a covariance no larger (ε > 0 fronts may have lost it).
        let covered = motions.iter().any(|m| {
            tmpnav_prm::search::walk_covers(
                (m.goal, m.cost, m.beliefs.last()),
                (cheapest.goal, cheapest.cost, cheapest.beliefs.last()),
            )
        });
        if !covered {
            let at = motions.partition_point(|m| m.cost <= cheapest.cost);
            motions.insert(at, cheapest);
        }
        let items = motions
            .iter()
            .filter(|m| request.wants(&[m.cost, m.goal_trace]))
            .map(|m| -> Result<Alternative, String> {
                let answer = feasible_answer(m)?;
                Ok(Alternative {
                    feasible: true,
                    values: answer.values,
                    state: answer.state,
                    motion_plan: request.want_motion_plans.then(|| self.plan_of(m)),
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Alternatives {
            items,
            omitted_bound: f64::INFINITY,
            complete: true,
        })
    }

    fn motion_plan(&self, call: &Call<'_>) -> Result<Option<MotionPlan>, String> {
        let motion = self.motion(call)?;
        let Ok(m) = motion else {
            return Ok(None);
        };
        Ok(Some(self.plan_of(&m)))
    }
}

impl<C: Configuration> BeliefPlugin<C> {
    /// Whether navigation actions answer stepwise (`alternatives=steps`, the default of
    /// `search=exact` for configurations 3 and 4).
    fn stepwise(&self) -> bool {
        self.engine.params.alternatives == AlternativesMode::Steps
            && matches!(
                C::KIND,
                CostKind::DistanceAndUncertainty | CostKind::Uncertainty
            )
    }

    /// Whether the cost's terminal term depends on where a walk started (configuration
    /// 3's distance); then walks from different starts neither merge nor compare.
    fn terminal_reads_start(&self) -> bool {
        C::KIND == CostKind::DistanceAndUncertainty
    }

    /// The factor `s` of walk dominance, `Σ_a ⪯ s·Σ_b` (and trace, in the quick test).
    fn walk_scale(&self) -> f64 {
        // Relaxed only as far as the host's task search relaxes costs and accounts for it
        // (`tmpnav.step_slack`): a host that compares exactly gets an exact comparison,
        // whose optimum it may then claim. Under a collision budget what ε then proves is
        // relative to a risk model whose covariances are inflated and a budget less
        // `risk_slack` per step (crate docs, "Steps", part (3)).
        let params = &self.engine.params;
        1.0 + params.epsilon.min(params.host_step_slack)
    }

    /// How far the risk so far of a dominating walk may exceed the dominated one's:
    /// `risk_slack` when the walks compare within a factor (`walk_scale() > 1`), else 0,
    /// so that exact comparisons stay exact.
    fn walk_risk_slack(&self) -> f64 {
        if self.walk_scale() > 1.0 {
            self.engine.params.risk_slack
        } else {
            0.0
        }
    }

    /// Dominance between in-progress walks (`alternatives=steps`): the same node (and
    /// start, where the terminal term reads it), a risk so far no larger (by more than
    /// [`Self::walk_risk_slack`]), and
    /// `Σ_a ⪯ (1 + ε)·Σ_b`, after the turn onto every outgoing edge when they arrived
    /// over different edges ([`Engine::walk_dominates`]). Offered whatever `dominance`
    /// says: it is the motion search's own pruning (the exact search's), which
    /// `dominance` never switched off. A completed state never dominates an in-progress
    /// one or the reverse (the planner does not compare them).
    fn walk_dominates(&self, a: &[u8], b: &[u8]) -> Result<Option<bool>, String> {
        let road = &self.engine.roadmap;
        let (n, e) = (road.nodes.len(), road.edges.len());
        if a.len() != b.len() {
            return Ok(Some(false));
        }
        let scale = self.walk_scale();
        // The planner asks this millions of times, mostly of walks a trace already tells
        // apart (trace is monotone in the Loewner order), so that is read off the bytes
        // first; the full decode, with its checks, is for the pairs that remain. (Both
        // are in progress here: equal lengths, one of them in progress.)
        let risk = |bytes: &[u8]| layout::number(bytes, layout::RISK);
        if a[layout::NODE] != b[layout::NODE]
            || layout::trace(a) > scale * layout::trace(b)
            || risk(a) > risk(b) + self.walk_risk_slack()
        {
            BeliefState::check_node(a, n)?;
            BeliefState::check_node(b, n)?;
            return Ok(Some(false));
        }
        let (a, b) = (InProgress::decode(a, n, e)?, InProgress::decode(b, n, e)?);
        if self.terminal_reads_start() && a.leg_start != b.leg_start {
            return Ok(Some(false));
        }
        Ok(Some(self.engine.walk_dominates(&a, &b, scale)))
    }

    /// Whether navigation actions answer with their Pareto fronts (also the answer of
    /// `alternatives=steps` to a host that does not ask for steps).
    fn pareto(&self) -> bool {
        matches!(
            self.engine.params.alternatives,
            AlternativesMode::Pareto | AlternativesMode::Steps
        ) && matches!(
            C::KIND,
            CostKind::DistanceAndUncertainty | CostKind::Uncertainty
        )
    }

    /// The waypoints of a motion.
    fn plan_of(&self, m: &Motion) -> MotionPlan {
        let waypoints = m
            .path
            .iter()
            .zip(&m.beliefs)
            .map(|(&node, b)| Waypoint {
                pose: [b.mean.x, b.mean.y, b.mean.z],
                covariance: std::array::from_fn(|i| b.cov[(i / 3, i % 3)]),
                node: Some(node as u64),
            })
            .collect();
        MotionPlan {
            instantiation: self.engine.node_label(m.goal),
            waypoints,
        }
    }
}

/// The answer of a feasible motion: its cost and goal trace, and the belief at its goal.
fn feasible_answer(m: &Motion) -> Result<Answer, String> {
    let belief = *m.beliefs.last().ok_or("a motion plan without beliefs")?;
    Ok(Answer {
        feasible: true,
        values: vec![m.cost, m.goal_trace],
        state: BeliefState {
            node: m.goal,
            belief,
        }
        .encode(),
    })
}

/// The answer when there is no motion: infeasible, with the least goal trace reached in
/// `bound` when η was what failed (∞ otherwise: no bound is claimed).
fn infeasible_answer(why: &Result<Motion, NoMotion>, state: &[u8]) -> Answer {
    Answer {
        feasible: false,
        values: vec![
            0.0,
            match why {
                Err(NoMotion::Eta { best_goal_trace }) => *best_goal_trace,
                // Within η but too risky: the least goal trace is not known here, and no
                // bound is claimed.
                _ => f64::INFINITY,
            },
        ],
        state: state.to_vec(),
    }
}

/// Declares a configuration type and exports its plugin from a cdylib:
/// `tmpnav_belief_plugin::configuration!(Config1, c"config1", PathLength, "…");`.
#[macro_export]
macro_rules! configuration {
    ($ty:ident, $name:literal, $kind:ident, $description:literal) => {
        /// The configuration this library exports.
        pub struct $ty;

        impl $crate::Configuration for $ty {
            const NAME: &'static ::std::ffi::CStr = $name;
            const VERSION: &'static ::std::ffi::CStr = $crate::VERSION;
            const DESCRIPTION: &'static ::std::ffi::CStr = $description;
            const KIND: $crate::CostKind = $crate::CostKind::$kind;
        }

        tmpnav_abi::export_plugin!($crate::BeliefPlugin<$ty>);
    };
}

/// The version every configuration reports (the workspace's).
pub const VERSION: &CStr =
    match CStr::from_bytes_with_nul(concat!(env!("CARGO_PKG_VERSION"), "\0").as_bytes()) {
        Ok(v) => v,
        Err(_) => c"0.0.0",
    };
