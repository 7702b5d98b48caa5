//! A planning session: a started plugin on a scenario, and plans made with it.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use tmpnav_host::{Plugin, PluginAttachment, PluginInfo, PluginOptions};
use tmpnav_task::attachment::{
    Alternatives, Answer, Attachment, AttachmentError, AttachmentState, Call, DominanceBounds,
    FamilySteps, MotionPlan, Request, Step, Waypoint,
};
use tmpnav_task::search::{Options, Outcome, Plan, SearchResult};
use tmpnav_task::task::{Operator, Task};
use tmpnav_world::Scenario;

/// Why a run produced no plan, with the exit code `tmpnav` uses for it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// Bad input: a file, a parameter, a PDDL error, a plugin refused at load.
    #[error("{0}")]
    Input(String),
    /// The plugin failed during planning (a fault, not an infeasible answer).
    #[error("{0}")]
    Plugin(String),
    /// Proven: no plan exists (the message names the action and the reason).
    #[error("{0}")]
    Unsolvable(String),
    /// A search limit stopped the planner before a plan was found.
    #[error("{0}")]
    Limit(String),
    /// Ctrl-C stopped the planner before a plan was found.
    #[error("{0}")]
    Interrupted(String),
}

impl PlanError {
    /// The `tmpnav` exit code (crates/cli/src/exit.rs).
    pub fn exit_code(&self) -> u8 {
        match self {
            PlanError::Input(_) | PlanError::Plugin(_) => 1,
            PlanError::Unsolvable(_) => 3,
            PlanError::Limit(_) => 4,
            PlanError::Interrupted(_) => 130,
        }
    }
}

/// Reads, parses and checks a domain and a problem.
pub fn load_problem(
    domain: &Path,
    problem: &Path,
) -> Result<(tmpnav_pddl::Domain, tmpnav_pddl::Problem), PlanError> {
    let read = |p: &Path| {
        std::fs::read_to_string(p)
            .map_err(|e| PlanError::Input(format!("cannot read {}: {e}", p.display())))
    };
    let dfile = tmpnav_pddl::SourceFile::new(domain.display().to_string(), read(domain)?);
    let pfile = tmpnav_pddl::SourceFile::new(problem.display().to_string(), read(problem)?);
    let d = tmpnav_pddl::parse_domain_file(&dfile).map_err(|d| PlanError::Input(d.render()))?;
    let diags = tmpnav_pddl::check_domain(&d);
    if diags.has_errors() {
        return Err(PlanError::Input(diags.render()));
    }
    let p = tmpnav_pddl::parse_problem_file(&pfile).map_err(|d| PlanError::Input(d.render()))?;
    let diags = tmpnav_pddl::check_problem(&d, &p);
    if diags.has_errors() {
        return Err(PlanError::Input(diags.render()));
    }
    Ok((d, p))
}

/// An attachment that counts the calls and the time spent in `evaluate` and
/// `evaluate_alternatives` (the motion searches) of the attachment it wraps.
pub struct Metered<'a> {
    inner: &'a dyn Attachment,
    calls: AtomicU64,
    nanos: AtomicU64,
}

impl<'a> Metered<'a> {
    /// Wraps `inner`.
    pub fn new(inner: &'a dyn Attachment) -> Self {
        Metered {
            inner,
            calls: AtomicU64::new(0),
            nanos: AtomicU64::new(0),
        }
    }
    /// `evaluate` and `evaluate_alternatives` calls so far.
    pub fn calls(&self) -> u64 {
        self.calls.load(Ordering::Relaxed)
    }
    /// Time inside `evaluate` and `evaluate_alternatives`, summed over threads.
    pub fn time(&self) -> Duration {
        Duration::from_nanos(self.nanos.load(Ordering::Relaxed))
    }
}

impl Attachment for Metered<'_> {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn indirect_fluents(&self) -> &[String] {
        self.inner.indirect_fluents()
    }
    fn trigger_fluent(&self) -> &str {
        self.inner.trigger_fluent()
    }
    fn initial_state(&self) -> Result<AttachmentState, AttachmentError> {
        self.inner.initial_state()
    }
    fn evaluate(&self, call: &Call<'_>) -> Result<Answer, AttachmentError> {
        let clock = Instant::now();
        let answer = self.inner.evaluate(call);
        let nanos = u64::try_from(clock.elapsed().as_nanos()).unwrap_or(u64::MAX);
        self.nanos.fetch_add(nanos, Ordering::Relaxed);
        self.calls.fetch_add(1, Ordering::Relaxed);
        answer
    }
    fn lower_bound(
        &self,
        action: &str,
        args: &[&str],
        trigger_args: &[&str],
    ) -> Result<Option<Vec<f64>>, AttachmentError> {
        self.inner.lower_bound(action, args, trigger_args)
    }
    fn dominates(&self, a: &[u8], b: &[u8]) -> Result<Option<bool>, AttachmentError> {
        self.inner.dominates(a, b)
    }
    fn state_key(&self, state: &[u8]) -> Result<Vec<u8>, AttachmentError> {
        self.inner.state_key(state)
    }
    fn dominance_key(&self, state: &[u8]) -> Result<Vec<u8>, AttachmentError> {
        self.inner.dominance_key(state)
    }
    fn dominance_bounds(&self, state: &[u8]) -> Result<Option<DominanceBounds>, AttachmentError> {
        self.inner.dominance_bounds(state)
    }
    fn motion_plan(&self, call: &Call<'_>) -> Result<Option<MotionPlan>, AttachmentError> {
        self.inner.motion_plan(call)
    }
    fn evaluate_alternatives(
        &self,
        call: &Call<'_>,
        request: &Request,
    ) -> Result<Alternatives, AttachmentError> {
        // Forwarded, so that the wrapped attachment's own alternatives are asked (the
        // trait's default would ask `evaluate` and see one).
        let clock = Instant::now();
        let set = self.inner.evaluate_alternatives(call, request);
        let nanos = u64::try_from(clock.elapsed().as_nanos()).unwrap_or(u64::MAX);
        self.nanos.fetch_add(nanos, Ordering::Relaxed);
        self.calls.fetch_add(1, Ordering::Relaxed);
        set
    }
    fn evaluate_steps(
        &self,
        call: &Call<'_>,
        request: &Request,
    ) -> Result<Option<Vec<Step>>, AttachmentError> {
        let clock = Instant::now();
        let steps = self.inner.evaluate_steps(call, request);
        let nanos = u64::try_from(clock.elapsed().as_nanos()).unwrap_or(u64::MAX);
        self.nanos.fetch_add(nanos, Ordering::Relaxed);
        self.calls.fetch_add(1, Ordering::Relaxed);
        steps
    }
    fn evaluate_step_family(
        &self,
        calls: &[Call<'_>],
        requests: &[Request],
    ) -> Result<FamilySteps, AttachmentError> {
        // Forwarded, so that the wrapped attachment's own family answer is asked; a shared
        // answer is one call into the plugin, a per-call answer one per call.
        let clock = Instant::now();
        let steps = self.inner.evaluate_step_family(calls, requests);
        let nanos = u64::try_from(clock.elapsed().as_nanos()).unwrap_or(u64::MAX);
        self.nanos.fetch_add(nanos, Ordering::Relaxed);
        let made = match &steps {
            Ok(FamilySteps::Shared(_)) => 1,
            Ok(FamilySteps::PerCall(answers)) => answers.len() as u64,
            Err(_) => 1,
        };
        self.calls.fetch_add(made, Ordering::Relaxed);
        steps
    }
    fn thread_safe(&self) -> bool {
        self.inner.thread_safe()
    }
}

/// An attachment that answers every infeasible call as feasible (with the values the
/// wrapped attachment gave), used only to explain why a problem has no plan: the plan it
/// allows shows which motion the real attachment refuses.
struct Optimistic<'a>(&'a dyn Attachment);

impl Attachment for Optimistic<'_> {
    fn name(&self) -> &str {
        self.0.name()
    }
    fn indirect_fluents(&self) -> &[String] {
        self.0.indirect_fluents()
    }
    fn trigger_fluent(&self) -> &str {
        self.0.trigger_fluent()
    }
    fn initial_state(&self) -> Result<AttachmentState, AttachmentError> {
        self.0.initial_state()
    }
    fn evaluate(&self, call: &Call<'_>) -> Result<Answer, AttachmentError> {
        let mut answer = self.0.evaluate(call)?;
        if !answer.feasible {
            answer.feasible = true;
            answer.values = vec![0.0; answer.values.len()];
        }
        Ok(answer)
    }
    fn evaluate_alternatives(
        &self,
        call: &Call<'_>,
        request: &Request,
    ) -> Result<Alternatives, AttachmentError> {
        // The wrapped attachment's alternatives; when none is feasible, the first (or a
        // new one, keeping the state) is made feasible at no cost.
        let mut set = self.0.evaluate_alternatives(call, request)?;
        if !set.items.iter().any(|a| a.feasible) {
            let n = self.0.indirect_fluents().len();
            match set.items.first_mut() {
                Some(first) => {
                    first.feasible = true;
                    first.values = vec![0.0; n];
                }
                None => set.items.push(tmpnav_task::attachment::Alternative {
                    feasible: true,
                    values: vec![0.0; n],
                    state: AttachmentState::from(call.state),
                    motion_plan: None,
                }),
            }
        }
        Ok(set)
    }
    fn state_key(&self, state: &[u8]) -> Result<Vec<u8>, AttachmentError> {
        self.0.state_key(state)
    }
    fn thread_safe(&self) -> bool {
        self.0.thread_safe()
    }
}

/// A plugin started on a scenario.
pub struct Session {
    /// What the plugin says about itself.
    pub info: PluginInfo,
    /// The started plugin.
    pub attachment: PluginAttachment,
    /// The scenario file.
    pub scenario_path: PathBuf,
    /// The scenario, parsed here too (for pictures, step length and reports).
    pub scenario: Scenario,
    /// The parameters passed to `create`.
    pub params: Vec<(String, String)>,
    /// Time of `create` (for the roadmap plugins: building the roadmap).
    pub create_time: Duration,
}

/// Our plugins, which accept `log` (another plugin might refuse an unknown key).
const OUR_PLUGINS: [&str; 4] = ["config1", "config2", "config3", "config4"];

/// Our plugins whose task-level belief dominance and alternatives depend on their
/// parameters (plugins/belief's crate docs: when the dominance is sound, and the
/// counter-example when it is not).
const BELIEF_DOMINANCE_PLUGINS: [&str; 2] = ["config3", "config4"];

/// Defaults of those plugins' parameters that decide what A* proves
/// (`tmpnav_belief_plugin::params`; a test of the workspace checks that they agree).
pub mod belief_defaults {
    /// `dominance`: on.
    pub const DOMINANCE: &str = "1";
    /// `search`: the paper's breadth-first search.
    pub const SEARCH: &str = "bfs";
    /// `epsilon` of the exact search.
    pub const EPSILON: f64 = 0.5;
    /// `pareto_ceiling`: walks up to twice the action's cheapest one.
    pub const PARETO_CEILING: f64 = 2.0;
    /// `risk_slack` of walks compared within ε under a collision budget.
    pub const RISK_SLACK: f64 = 1e-4;
}

/// What an optimum that A* proves over a plugin's answers ranges over: each navigation
/// action is a deterministic action whose cost and successor state are the plugin's one
/// answer for its start state, so other motions the plugin did not return are not compared.
pub const OPTIMAL_AMONG_PLUGIN_ANSWERS: &str =
    "plans whose navigation actions take the plugin's motion for their start state";

/// What it ranges over when config3/config4 answer with their exact Pareto fronts
/// (ε = 0, no collision budget): every walk on the roadmap.
pub const OPTIMAL_AMONG_ROADMAP_WALKS: &str = "plans whose navigation actions take any walk on the plugin's roadmap (its exact Pareto fronts)";

/// What it ranges over when config3/config4 answer navigation stepwise at ε = 0: every
/// walk on the roadmap within η and the budget.
pub const OPTIMAL_AMONG_STEPWISE_WALKS: &str = "plans whose navigation actions take any walk of at least one edge on the plugin's roadmap that ends within η (and keeps its summed collision risk within the budget, when one is set), planned edge by edge";

/// The value of parameter `key` among `params`, if passed.
fn param_in<'p>(params: &'p [(String, String)], key: &str) -> Option<&'p str> {
    params
        .iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
}

/// Whether our config3/config4 `name` answers navigation stepwise with `params`
/// (`alternatives=steps`, the default of `search=exact`).
fn stepwise_with(name: &str, params: &[(String, String)]) -> bool {
    BELIEF_DOMINANCE_PLUGINS.contains(&name)
        && param_in(params, "search").unwrap_or(belief_defaults::SEARCH) == "exact"
        && !matches!(
            param_in(params, "alternatives"),
            Some("cheapest" | "pareto")
        )
}

/// The belief plugins' `epsilon` with `params`.
fn epsilon_with(params: &[(String, String)]) -> f64 {
    param_in(params, "epsilon")
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or(belief_defaults::EPSILON)
}

/// The belief plugins' collision budget with `params` on `scenario`
/// (`collision_probability`, or the scenario's; none when neither gives one); 1 or more:
/// none.
fn collision_budget_with(params: &[(String, String)], scenario: &Scenario) -> f64 {
    param_in(params, "collision_probability")
        .and_then(|v| v.parse::<f64>().ok())
        .or(scenario.planner.collision_probability)
        .unwrap_or(1.0)
}

/// [`Session::step_slack`] from a plugin's name, its parameters and the scenario.
fn step_slack_for(name: &str, params: &[(String, String)]) -> f64 {
    let epsilon = epsilon_with(params);
    if stepwise_with(name, params) && epsilon > 0.0 {
        epsilon
    } else {
        0.0
    }
}

impl Session {
    /// Loads the plugin (a name or a path), reads the scenario and starts the plugin on
    /// it with `params`. With `verbose`, our roadmap plugins print their roadmap's size
    /// and build time on stderr (parameter `log=1`).
    pub fn start(
        plugin: &str,
        scenario_path: &Path,
        params: &[(String, String)],
        verbose: bool,
    ) -> Result<Session, PlanError> {
        Self::start_with(
            plugin,
            scenario_path,
            params,
            verbose,
            &PluginOptions::default(),
        )
    }

    /// [`Session::start`] with host options (e.g. a per-call time limit).
    pub fn start_with(
        plugin: &str,
        scenario_path: &Path,
        params: &[(String, String)],
        verbose: bool,
        options: &PluginOptions,
    ) -> Result<Session, PlanError> {
        let scenario =
            Scenario::load(scenario_path).map_err(|e| PlanError::Input(e.to_string()))?;
        let text = std::fs::read_to_string(scenario_path).map_err(|e| {
            PlanError::Input(format!("cannot read {}: {e}", scenario_path.display()))
        })?;
        let loaded = Plugin::load(plugin).map_err(|e| PlanError::Input(e.to_string()))?;
        let info = loaded.info().clone();
        // Every plugin gets the scenario's path and directory (`tmpnav.scenario_path`,
        // `tmpnav.scenario_dir`), so it can resolve the scenario's relative map file.
        let mut params = tmpnav_host::reserved::with_reserved(params, Some(scenario_path))
            .map_err(PlanError::Input)?;
        if let Some(threads) = options.threads {
            params.push(tmpnav_host::reserved::threads_param(threads));
        }
        // The task search's slack for walks in progress, which `plan` grants and accounts
        // for (`Session::step_slack`), told to the plugin so that it relaxes by as much.
        let slack = step_slack_for(&info.name, &params);
        if slack > 0.0 {
            params.push(tmpnav_host::reserved::step_slack_param(slack));
        }
        if verbose
            && OUR_PLUGINS.contains(&info.name.as_str())
            && !params.iter().any(|(k, _)| k == "log")
        {
            params.push(("log".to_owned(), "1".to_owned()));
        }
        let clock = Instant::now();
        let attachment = loaded.create_with(&params, &text, options).map_err(|e| {
            let message = e.to_string();
            if message.contains("not reachable from the start") {
                PlanError::Unsolvable(format!(
                    "no plan: every navigation action to these regions is infeasible: {message}"
                ))
            } else {
                PlanError::Input(message)
            }
        })?;
        Ok(Session {
            info,
            attachment,
            scenario_path: scenario_path.to_owned(),
            scenario,
            params,
            create_time: clock.elapsed(),
        })
    }

    /// The value of parameter `key` as passed, if it was.
    pub fn param(&self, key: &str) -> Option<&str> {
        param_in(&self.params, key)
    }

    /// Why A* over this plugin proves no optimum even when it finishes, if it does not,
    /// and what it proves instead. For our config3 and config4 (plugins/belief's crate
    /// docs): the belief dominance with one alternative per action (`search=bfs`, or
    /// `alternatives=cheapest`) is a heuristic; with Pareto alternatives it is sound, and
    /// A* is optimal on the roadmap at ε = 0 without a collision budget, within
    /// `(1 + ε)^H` at ε > 0, and unproven with a budget (its risk allowance).
    pub fn unproven_pruning(&self) -> Option<String> {
        if !BELIEF_DOMINANCE_PLUGINS.contains(&self.info.name.as_str()) {
            return None;
        }
        let name = &self.info.name;
        let dominance = !matches!(
            self.param("dominance")
                .unwrap_or(belief_defaults::DOMINANCE),
            "0" | "off" | "false"
        );
        let exact = self.param("search").unwrap_or(belief_defaults::SEARCH) == "exact";
        let pareto = exact && self.param("alternatives") != Some("cheapest");
        let budget = self.collision_budget();
        if self.stepwise() {
            // Steps (plugins/belief's crate docs, "Steps"): every walk is a path of the task
            // search; its dominance is exact at ε = 0.
            let epsilon = self.epsilon();
            let within_budget = if budget < 1.0 {
                let slack = self
                    .param("risk_slack")
                    .and_then(|v| v.parse::<f64>().ok())
                    .unwrap_or(belief_defaults::RISK_SLACK);
                format!(
                    " and keep the collision budget ({budget}) less H·{slack} (`risk_slack`) when every covariance the risk model reads is inflated by a further (1 + ε)^H"
                )
            } else {
                String::new()
            };
            return (epsilon > 0.0).then(|| format!(
                "{name} answers navigation stepwise with ε = {epsilon}: the plan (itself within η and the budget) is proven within a factor (1 + ε)^H of the optimum among plans on the roadmap whose walks end within η / (1 + ε)^H{within_budget}, H the roadmap edges of that optimum; pass `--param epsilon=0` for a proven optimum (slower)"
            ));
        }
        if !pareto {
            return dominance.then(|| {
                format!(
                    "{name} prunes task states with its belief dominance (`dominance=1`) while it answers one motion per action, a rule proven for the next action only; pass `--param dominance=0` for a proven optimum (slower), or `--param search=exact` for Pareto alternatives"
                )
            });
        }
        if budget < 1.0 {
            return Some(format!(
                "{name}'s exact search runs with a collision budget (collision_probability = {budget}), whose risk allowance lets a label dominate a slightly riskier one, so its Pareto fronts may miss walks; pass `--param collision_probability=1` for a proven optimum"
            ));
        }
        let epsilon = self.epsilon();
        let ceiling = match self.param("pareto_ceiling") {
            Some("inf") => f64::INFINITY,
            Some(v) => v.parse::<f64>().unwrap_or(belief_defaults::PARETO_CEILING),
            None => belief_defaults::PARETO_CEILING,
        };
        let over = if ceiling.is_finite() {
            format!(
                "among plans whose every walk costs at most {ceiling} times its action's cheapest walk (`pareto_ceiling`)"
            )
        } else {
            "among all plans on the roadmap".to_owned()
        };
        match (epsilon > 0.0, ceiling.is_finite()) {
            (false, false) => None,
            (false, true) => Some(format!(
                "{name} offers each action its Pareto walks up to a ceiling: the plan is proven optimal {over}; pass `--param pareto_ceiling=inf` for the optimum on the roadmap (slower)"
            )),
            (true, _) => Some(format!(
                "{name}'s exact search prunes within ε = {epsilon}: the plan is proven within a factor (1 + ε)^H of the optimum {over} whose walks end within η / (1 + ε)^H, H the optimal plan's roadmap edges; pass `--param epsilon=0` (and `pareto_ceiling=inf`) for a proven optimum (slower)"
            )),
        }
    }

    /// Whether our config3/config4 answer navigation stepwise here (`alternatives=steps`,
    /// the default of `search=exact`).
    fn stepwise(&self) -> bool {
        stepwise_with(&self.info.name, &self.params)
    }

    /// The `epsilon` the belief plugins run with.
    fn epsilon(&self) -> f64 {
        epsilon_with(&self.params)
    }

    /// The task search's slack for in-progress dominance ([`Options::step_slack`]): the
    /// belief plugins' `epsilon` when they answer stepwise (their dominance relaxes Σ by
    /// the same factor, told by `tmpnav.step_slack`, and their crate docs prove the bound
    /// for both together, under a collision budget against inflated risks), else 0.
    pub fn step_slack(&self) -> f64 {
        step_slack_for(&self.info.name, &self.params)
    }

    /// The belief plugins' collision budget (`collision_probability`, or the scenario's);
    /// 1 or more: none.
    fn collision_budget(&self) -> f64 {
        collision_budget_with(&self.params, &self.scenario)
    }

    /// Whether an optimum A* proves here ranges over every roadmap walk (config3/config4
    /// with exact Pareto fronts) rather than over the plugin's one motion per action.
    fn optimal_over_walks(&self) -> bool {
        BELIEF_DOMINANCE_PLUGINS.contains(&self.info.name.as_str())
            && self.param("search").unwrap_or(belief_defaults::SEARCH) == "exact"
            && self.param("alternatives") != Some("cheapest")
            && self.unproven_pruning().is_none()
    }

    /// The step length the motion plans were driven with.
    pub fn step_length(&self) -> f64 {
        self.param("step_length")
            .and_then(|v| v.parse().ok())
            .unwrap_or(self.scenario.planner.step_length)
    }

    /// Plans `problem` with this session's plugin as the attachment.
    pub fn plan(
        &self,
        domain: &tmpnav_pddl::Domain,
        problem: &tmpnav_pddl::Problem,
        options: &Options,
    ) -> Result<PlanRun, PlanError> {
        let clock = Instant::now();
        let metered = Metered::new(&self.attachment);
        let options = &Options {
            step_slack: self.step_slack(),
            ..options.clone()
        };
        let solved = tmpnav_task::solve(domain, problem, Some(&metered), options);
        let (task, result) = solved.map_err(|e| match e {
            tmpnav_task::SolveError::Ground(g) => PlanError::Input(g.to_string()),
            tmpnav_task::SolveError::Search(s) => PlanError::Plugin(s.to_string()),
        })?;
        let unproven = self.unproven_pruning();
        let (plan, status) = match &result.outcome {
            Outcome::Solved { plan, optimal } => (
                plan.clone(),
                if *optimal && unproven.is_none() {
                    Status::Optimal
                } else {
                    Status::Solved
                },
            ),
            Outcome::Unsolvable if self.stepwise() && self.step_slack() > 0.0 => {
                // Not a proof: a walk kept within ε may end above η, or exceed the budget,
                // where the one it pruned would not have (plugins/belief's crate docs,
                // "Steps" (3)).
                let budget = self.collision_budget();
                let keep = if budget < 1.0 {
                    format!("end within η and keep the collision budget ({budget})")
                } else {
                    "end within η".to_owned()
                };
                return Err(PlanError::Unsolvable(format!(
                    "no plan found (the search ran out of nodes after expanding {}), which does not prove there is none: walks compared within ε = {} may prune the only ones that {keep}; pass `--param epsilon=0` for a complete search (slower). What an explanation finds: {}",
                    result.stats.expanded,
                    self.epsilon(),
                    self.explain(
                        domain,
                        problem,
                        &within_what_is_left(options, clock, result.stats.expanded),
                    )
                )));
            }
            Outcome::Unsolvable => {
                let why = self.explain(
                    domain,
                    problem,
                    &within_what_is_left(options, clock, result.stats.expanded),
                );
                return Err(PlanError::Unsolvable(if why.starts_with("no plan") {
                    why
                } else {
                    format!(
                        "no plan: the task search proved none exists (it ran out of nodes after expanding {}); {why}",
                        result.stats.expanded
                    )
                }));
            }
            Outcome::LimitReached {
                limit,
                best: Some(best),
            } => (
                best.clone(),
                if *limit == tmpnav_task::search::Limit::Interrupted {
                    Status::Interrupted
                } else {
                    Status::LimitReached
                },
            ),
            Outcome::LimitReached { limit, best: None } => {
                if *limit == tmpnav_task::search::Limit::Interrupted {
                    return Err(PlanError::Interrupted(format!(
                        "the task search was interrupted after expanding {} nodes, before a plan was found",
                        result.stats.expanded
                    )));
                }
                return Err(PlanError::Limit(format!(
                    "the task search stopped ({limit}) after expanding {} nodes, before a plan was found",
                    result.stats.expanded
                )));
            }
        };
        let mut nav = Vec::with_capacity(plan.steps.len());
        for step in &plan.steps {
            nav.push(self.nav_step(&task, step)?);
        }
        let total = clock.elapsed();
        let motion = metered.time();
        let task_time = result
            .stats
            .time
            .saturating_sub(motion.min(result.stats.time));
        let optimal_among = (status == Status::Optimal).then(|| {
            let over = if self.optimal_over_walks() && self.stepwise() {
                OPTIMAL_AMONG_STEPWISE_WALKS
            } else if self.optimal_over_walks() {
                OPTIMAL_AMONG_ROADMAP_WALKS
            } else {
                OPTIMAL_AMONG_PLUGIN_ANSWERS
            };
            if task.has_durative_actions() {
                format!("{over}, scheduled sequentially")
            } else {
                over.to_owned()
            }
        });
        let not_proven = match &result.outcome {
            Outcome::Solved { optimal: true, .. } => unproven,
            _ => None,
        };
        Ok(PlanRun {
            optimal_among,
            not_proven,
            calls: metered.calls(),
            timings: Timings {
                create: self.create_time,
                task_search: task_time,
                motion_search: motion,
                total,
            },
            task,
            result,
            plan,
            status,
            nav,
        })
    }

    fn nav_step(
        &self,
        task: &Task,
        step: &tmpnav_task::search::PlanStep,
    ) -> Result<Option<NavStep>, PlanError> {
        let op = &task.operators[step.op];
        let (Some(_), Some(state)) = (op.attachment_trigger, &step.attachment_state) else {
            return Ok(None);
        };
        if !op.calls_attachment {
            return Ok(None);
        }
        let (args, trigger_args) = task.call_arguments(op);
        let call = Call {
            action: &op.name,
            args: &args,
            trigger_args: &trigger_args,
            state,
            is_heuristic: false,
        };
        let names = self.attachment.indirect_fluents();
        let values = step.indirect_values.clone().unwrap_or_default();
        let plan = if step.steps.is_empty() {
            self.motion_of_step(task, op, &call, step.alternative, &values)?
        } else {
            self.motion_of_steps(task, op, &call, &step.steps, &values)?
        };
        let value_of = |name: &str| {
            names
                .iter()
                .position(|n| n == name)
                .and_then(|i| values.get(i).copied())
        };
        let (instantiation, waypoints) = match plan {
            Some(p) => (Some(p.instantiation), p.waypoints),
            None => (None, Vec::new()),
        };
        let segments = segments(&waypoints, self.step_length());
        Ok(Some(NavStep {
            from: trigger_args
                .first()
                .map_or(String::new(), |s| (*s).to_owned()),
            to: trigger_args
                .get(1)
                .map_or(String::new(), |s| (*s).to_owned()),
            instantiation,
            alternative: step.alternative.unwrap_or(0),
            external: value_of("external"),
            bound: value_of("bound"),
            values: names.iter().cloned().zip(values.iter().copied()).collect(),
            path_length: segments.iter().fold(0.0, |acc, s| acc + s.length),
            waypoints,
            segments,
        }))
    }

    /// The motion plan of the alternative a plan step took: every alternative of the
    /// step's call asked again, now with motion plans, and the recorded one taken. Its
    /// values must be the ones the search used (the plugin is a pure function of the
    /// call), or the plan would show a motion it was not costed with.
    fn motion_of_step(
        &self,
        task: &Task,
        op: &Operator,
        call: &Call<'_>,
        alternative: Option<usize>,
        values: &[f64],
    ) -> Result<Option<MotionPlan>, PlanError> {
        let plugin_error = |e: AttachmentError| PlanError::Plugin(e.to_string());
        let weights = tmpnav_task::costs::indirect_weights(task, op);
        let all = tmpnav_task::outcomes::gather(&self.attachment, call, &weights, true)
            .map_err(plugin_error)?;
        let index = alternative.unwrap_or(0);
        let Some(taken) = all.get(index) else {
            return Err(PlanError::Plugin(format!(
                "plugin `{}` answered {} with {} alternatives for the motion plans, but the                  search took alternative {index}: a plugin must answer the same call the same way",
                self.info.name,
                op.display_name(),
                all.len()
            )));
        };
        if !taken.feasible || taken.values != values {
            return Err(PlanError::Plugin(format!(
                "plugin `{}` answered {} differently when asked for the motion plans                  (alternative {index}: values {:?}, the search had {values:?}): a plugin must                  answer the same call the same way",
                self.info.name,
                op.display_name(),
                taken.values
            )));
        }
        Ok(taken.motion_plan.clone())
    }

    /// The motion plan of a stepwise action: each of its steps asked again, now with
    /// motion plans, and the motions of the steps taken joined (a step's first waypoint is
    /// the previous step's last). The last step's values must be the ones the search used.
    fn motion_of_steps(
        &self,
        task: &Task,
        op: &Operator,
        call: &Call<'_>,
        taken: &[tmpnav_task::search::StepTaken],
        values: &[f64],
    ) -> Result<Option<MotionPlan>, PlanError> {
        let plugin_error = |e: AttachmentError| PlanError::Plugin(e.to_string());
        let weights = tmpnav_task::costs::indirect_weights(task, op);
        let request = Request {
            want_motion_plans: true,
            ..Request::everything(weights)
        };
        let mut joined = MotionPlan::default();
        for (k, t) in taken.iter().enumerate() {
            let asked = Call {
                state: &t.state,
                ..*call
            };
            let steps = self
                .attachment
                .evaluate_steps(&asked, &request)
                .map_err(plugin_error)?;
            let differently = |what: String| {
                PlanError::Plugin(format!(
                    "plugin `{}` answered {} stepwise differently when asked for the motion plans ({what}): a plugin must answer the same call the same way",
                    self.info.name,
                    op.display_name()
                ))
            };
            let last = k + 1 == taken.len();
            // Positions count among the steps of their kind (`StepTaken::index`).
            let Some(step) = steps
                .as_ref()
                .and_then(|s| s.iter().filter(|s| s.finished == last).nth(t.index))
            else {
                return Err(differently(format!(
                    "step {} of call {k} is missing",
                    t.index
                )));
            };
            if !step.feasible || step.finished != last || (last && step.values != values) {
                return Err(differently(format!(
                    "step {} of call {k}: feasible {}, finished {}, values {:?}; the search had values {values:?}",
                    t.index, step.feasible, step.finished, step.values
                )));
            }
            if let Some(plan) = &step.motion_plan {
                let skip = usize::from(!joined.waypoints.is_empty());
                joined
                    .waypoints
                    .extend(plan.waypoints.iter().skip(skip).cloned());
                if last {
                    joined.instantiation.clone_from(&plan.instantiation);
                }
            }
        }
        Ok((!joined.waypoints.is_empty()).then_some(joined))
    }

    /// Why no plan exists: plan again with every infeasible answer accepted, then name
    /// the first action of that plan the plugin refuses and its reason.
    fn explain(
        &self,
        domain: &tmpnav_pddl::Domain,
        problem: &tmpnav_pddl::Problem,
        options: &Options,
    ) -> String {
        if options.limits.time_limit.is_some_and(|t| t.is_zero()) {
            return "no time was left within the time limit to plan again with every motion accepted and name the refused one".to_owned();
        }
        let optimistic = Optimistic(&self.attachment);
        // Any plan names the refused action: no anytime phase, and no progress reports
        // (they would read as plans of the real problem).
        let options = &Options {
            anytime: false,
            on_plan: None,
            ..options.clone()
        };
        let (task, result) = match tmpnav_task::solve(domain, problem, Some(&optimistic), options) {
            Ok(solved) => solved,
            Err(e) => {
                return format!(
                    "planning again with every motion accepted, to name the refused one, failed: {e}"
                );
            }
        };
        let plan = match result.outcome {
            Outcome::Solved { plan, .. }
            | Outcome::LimitReached {
                best: Some(plan), ..
            } => plan,
            Outcome::Unsolvable => {
                return "no plan: the problem has no plan even if every motion were feasible"
                    .to_owned();
            }
            Outcome::LimitReached { limit, best: None } => {
                // Said whether or not the search proved anything: an ε-pruned search
                // under a budget proves nothing (the caller says so).
                return format!(
                    "planning again with every motion accepted, to name the refused one, stopped ({limit}) before a plan"
                );
            }
        };
        let eta = self
            .param("eta")
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(self.scenario.planner.eta);
        for step in &plan.steps {
            let op = &task.operators[step.op];
            let (Some(_), Some(state)) = (op.attachment_trigger, &step.attachment_state) else {
                continue;
            };
            let (args, trigger_args) = task.call_arguments(op);
            let call = Call {
                action: &op.name,
                args: &args,
                trigger_args: &trigger_args,
                state,
                is_heuristic: false,
            };
            let weights = tmpnav_task::costs::indirect_weights(&task, op);
            let Ok(all) = tmpnav_task::outcomes::gather(&self.attachment, &call, &weights, false)
            else {
                continue;
            };
            if all.iter().any(|a| a.feasible) {
                continue;
            }
            // An infeasible answer's values say why (the belief plugins: the least
            // goal-covariance trace reachable as `bound`).
            let answer = all.into_iter().next().map_or_else(
                || Answer {
                    feasible: false,
                    values: Vec::new(),
                    state: AttachmentState::from(call.state),
                },
                |a| Answer {
                    feasible: false,
                    values: a.values,
                    state: a.state,
                },
            );
            let to = trigger_args.get(1).copied().unwrap_or("?");
            let bound = self
                .attachment
                .indirect_fluents()
                .iter()
                .position(|n| n == "bound")
                .and_then(|i| answer.values.get(i).copied());
            let reason = match bound {
                Some(b) if b.is_finite() => format!(
                    "η = {eta} cannot be met: the least goal-covariance trace reachable at any instantiation of `{to}` is {b:.4}"
                ),
                Some(_) => format!(
                    "region `{to}` cannot be reached on the roadmap, or only by motions whose collision risk exceeds the budget (`collision_probability`)"
                ),
                None => format!("the plugin `{}` answers infeasible", self.info.name),
            };
            return format!("no plan: {} is infeasible: {reason}", op.display_name());
        }
        "no plan: the motion constraints rule out every task plan (no single action is to blame)"
            .to_owned()
    }
}

/// Whether the plan was proven optimal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// A* with an admissible heuristic.
    Optimal,
    /// A plan, optimality not proven.
    Solved,
    /// A search limit stopped the search: the best plan found so far.
    LimitReached,
    /// Ctrl-C stopped the search: the best plan found so far.
    Interrupted,
}

impl Status {
    /// `optimal` or `solved`.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Optimal => "optimal",
            Status::Solved => "solved",
            Status::LimitReached => "limit reached",
            Status::Interrupted => "interrupted",
        }
    }

    /// Whether the search stopped before it finished (the plan is only the best so far).
    pub fn stopped_early(self) -> bool {
        matches!(self, Status::LimitReached | Status::Interrupted)
    }
}

/// Where the time of a run went.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timings {
    /// The plugin's `create` (for roadmap plugins: sampling, connection, edge transfers).
    pub create: Duration,
    /// Task search, excluding the time inside the plugin.
    pub task_search: Duration,
    /// Inside the plugin's `evaluate` (motion searches), summed over threads.
    pub motion_search: Duration,
    /// Planning and collecting the motion plans (excluding `create`).
    pub total: Duration,
}

/// One straight piece of a motion plan as the robot drives it (DESIGN.md §4): a turn in
/// place, then `steps` equal straight steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// The turn in place onto the segment's heading (rad).
    pub turn: f64,
    /// The heading of the segment (rad).
    pub heading: f64,
    /// Length (m).
    pub length: f64,
    /// Number of straight steps.
    pub steps: usize,
    /// Length of each step (m).
    pub step: f64,
}

fn wrap(a: f64) -> f64 {
    tmpnav_world::wrap_angle(a)
}

/// The nominal controls between consecutive waypoints.
fn segments(waypoints: &[Waypoint], step_length: f64) -> Vec<Segment> {
    let mut heading = waypoints.first().map_or(0.0, |w| w.pose[2]);
    let mut out = Vec::new();
    for pair in waypoints.windows(2) {
        let (a, b) = (pair[0].pose, pair[1].pose);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let length = dx.hypot(dy);
        if length <= 0.0 {
            continue;
        }
        let edge_heading = dy.atan2(dx);
        let steps = ((length / step_length - 1e-9).ceil() as usize).max(1);
        out.push(Segment {
            turn: wrap(edge_heading - heading),
            heading: edge_heading,
            length,
            steps,
            step: length / steps as f64,
        });
        heading = edge_heading;
    }
    out
}

/// The motion behind one navigation action of the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct NavStep {
    /// First trigger argument.
    pub from: String,
    /// Second trigger argument.
    pub to: String,
    /// The instantiation the plugin chose, when it gave a motion plan.
    pub instantiation: Option<String>,
    /// Which of the call's alternatives the plan took (ABI 1.1; 0 when there is one).
    pub alternative: usize,
    /// `external`, when the plugin writes it.
    pub external: Option<f64>,
    /// `bound`, when the plugin writes it.
    pub bound: Option<f64>,
    /// Every indirect value, by fluent name.
    pub values: Vec<(String, f64)>,
    /// Poses and covariances at every node, start and goal included.
    pub waypoints: Vec<Waypoint>,
    /// Nominal controls between the waypoints.
    pub segments: Vec<Segment>,
    /// Driven length (m).
    pub path_length: f64,
}

impl NavStep {
    /// trace(Σ) at the goal waypoint.
    pub fn goal_trace(&self) -> Option<f64> {
        self.waypoints
            .last()
            .map(|w| w.covariance[0] + w.covariance[4] + w.covariance[8])
    }
}

/// A solved run.
pub struct PlanRun {
    /// The grounded task.
    pub task: Task,
    /// The search result (counters, bound).
    pub result: SearchResult,
    /// The plan.
    pub plan: Plan,
    /// Proven optimal or not.
    pub status: Status,
    /// With [`Status::Optimal`]: the plans the optimum ranges over.
    pub optimal_among: Option<String>,
    /// When A* finished but proves no optimum: why (a heuristic pruning).
    pub not_proven: Option<String>,
    /// Per plan step, the motion behind it (`None` for actions without one).
    pub nav: Vec<Option<NavStep>>,
    /// Times.
    pub timings: Timings,
    /// Plugin `evaluate` calls (cache misses of the task search).
    pub calls: u64,
}

impl PlanRun {
    /// The plan in IPC format.
    pub fn ipc(&self) -> String {
        tmpnav_task::plan_output::format_plan(&self.task, &self.plan)
    }

    /// The navigation steps with their action text.
    pub fn navigation(&self) -> impl Iterator<Item = (String, &NavStep)> {
        self.plan.steps.iter().zip(&self.nav).filter_map(|(s, n)| {
            n.as_ref()
                .map(|n| (self.task.operators[s.op].display_name(), n))
        })
    }

    /// Sum of the driven lengths of every navigation action (m).
    pub fn path_length(&self) -> f64 {
        self.nav
            .iter()
            .flatten()
            .fold(0.0, |acc, n| acc + n.path_length)
    }

    /// trace(Σ) at the end of the last navigation action.
    pub fn final_trace(&self) -> Option<f64> {
        self.nav
            .iter()
            .flatten()
            .last()
            .and_then(NavStep::goal_trace)
    }
}

/// `options` with the time limit lowered by what the run since `clock` has spent and the
/// node limit by the `expanded` nodes of its search, so that an explanation planned after
/// a search fits in the user's `--time-limit` and `--max-nodes` with it.
fn within_what_is_left(options: &Options, clock: Instant, expanded: u64) -> Options {
    let mut left = options.clone();
    left.limits.max_nodes = options
        .limits
        .max_nodes
        .map(|m| m.saturating_sub(expanded).max(1));
    left.limits.time_limit = options
        .limits
        .time_limit
        .map(|t| t.saturating_sub(clock.elapsed()));
    left
}

#[cfg(test)]
mod tests {
    use super::belief_defaults;
    use tmpnav_belief_plugin::params as plugin;

    /// An explanation after a search gets what the search left of the time limit, none
    /// once it is spent, and no limit without one.
    #[test]
    fn an_explanation_gets_what_is_left_of_the_time_limit() {
        use std::time::{Duration, Instant};
        let mut options = tmpnav_task::search::Options::default();
        let Some(started) = Instant::now().checked_sub(Duration::from_secs(2)) else {
            return;
        };
        options.limits.time_limit = Some(Duration::from_secs(1));
        let left = super::within_what_is_left(&options, started, 0);
        assert_eq!(left.limits.time_limit, Some(Duration::ZERO));
        options.limits.time_limit = Some(Duration::from_secs(3600));
        let left = super::within_what_is_left(&options, started, 0);
        assert!(
            left.limits
                .time_limit
                .is_some_and(|t| t <= Duration::from_secs(3598))
        );
        options.limits.time_limit = None;
        assert_eq!(
            super::within_what_is_left(&options, started, 0)
                .limits
                .time_limit,
            None
        );
    }

    /// What `tmpnav plan` states about the belief plugins' optimality rests on their
    /// defaults: the copies here must be theirs.
    #[test]
    fn belief_defaults_are_the_plugins_own() {
        assert_eq!(belief_defaults::DOMINANCE, plugin::DEFAULT_DOMINANCE);
        assert_eq!(belief_defaults::SEARCH, plugin::DEFAULT_SEARCH.as_str());
        assert_eq!(belief_defaults::EPSILON, plugin::DEFAULT_EPSILON);
        assert_eq!(
            belief_defaults::PARETO_CEILING,
            plugin::DEFAULT_PARETO_CEILING
        );
        assert_eq!(belief_defaults::RISK_SLACK, plugin::DEFAULT_RISK_SLACK);
    }

    /// The plan crate's reading of the collision budget (none unless given) is the
    /// plugins': with their default parameters on the shipped scenarios, neither the
    /// exact nor the breadth-first search of config3 or config4 has a budget.
    #[test]
    fn no_collision_budget_by_default_here_and_in_the_plugins() {
        use tmpnav_belief_plugin::{CostKind, engine::collision_budget};
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        for name in ["office", "willow", "lab"] {
            let path = root.join(format!("scenarios/{name}.json"));
            let scenario = tmpnav_world::Scenario::load(&path).expect("a shipped scenario");
            for search in ["exact", "bfs"] {
                let pairs = [("search", search)];
                let params =
                    plugin::Params::parse(&pairs, &scenario.planner).expect("default parameters");
                for kind in [CostKind::Uncertainty, CostKind::DistanceAndUncertainty] {
                    assert_eq!(
                        collision_budget(kind, &params),
                        f64::INFINITY,
                        "{name}, {search}, {kind:?}"
                    );
                }
                let owned = [("search".to_owned(), search.to_owned())];
                assert!(
                    super::collision_budget_with(&owned, &scenario) >= 1.0,
                    "{name}, {search}"
                );
            }
        }
    }
}
