//! The semantic-attachment path: a history-dependent in-process attachment ("fatigue":
//! every trip costs distance × (1 + 0.1 · trips made so far), the trip count carried in the
//! attachment state) must give the brute-force optimum, and the planner must honour
//! infeasible answers, the cache and dominance.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{Office, domain_path};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use tmpnav_task::attachment::{Answer, Attachment, AttachmentError, AttachmentState, Call};
use tmpnav_task::heuristic::HeuristicKind;
use tmpnav_task::search::{Options, Outcome, SearchKind};

/// What an attachment is asked: action, arguments, state.
type Question = (String, Vec<String>, Vec<u8>);

struct Fatigue {
    office: Office,
    indirect: Vec<String>,
    calls: AtomicU64,
    /// Every (action, arguments, state) asked, and how many calls repeated one: with the
    /// search's answer cache, none may.
    asked: std::sync::Mutex<std::collections::HashSet<Question>>,
    repeated: AtomicU64,
    /// A (from, to) pair the attachment refuses while fewer than `n` trips were made.
    refuse: Option<(String, String, u32)>,
    use_dominance: bool,
    threads_ok: bool,
}

impl Fatigue {
    fn new(office: Office) -> Fatigue {
        Fatigue {
            office,
            indirect: vec!["external".to_owned(), "bound".to_owned()],
            calls: AtomicU64::new(0),
            asked: std::sync::Mutex::new(std::collections::HashSet::new()),
            repeated: AtomicU64::new(0),
            refuse: None,
            use_dominance: false,
            threads_ok: false,
        }
    }
    fn index(&self, name: &str) -> Result<usize, AttachmentError> {
        self.office
            .names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| AttachmentError {
                attachment: "fatigue".into(),
                call: "evaluate".into(),
                message: format!("unknown region {name}"),
            })
    }
    fn trips(state: &[u8]) -> u32 {
        u32::from_le_bytes(state[..4].try_into().unwrap())
    }
}

impl Attachment for Fatigue {
    fn name(&self) -> &str {
        "fatigue"
    }
    fn indirect_fluents(&self) -> &[String] {
        &self.indirect
    }
    fn trigger_fluent(&self) -> &str {
        "triggered"
    }
    fn initial_state(&self) -> Result<AttachmentState, AttachmentError> {
        Ok(Arc::from(0u32.to_le_bytes().to_vec()))
    }
    fn evaluate(&self, call: &Call<'_>) -> Result<Answer, AttachmentError> {
        self.calls.fetch_add(1, Ordering::Relaxed);
        let key = (
            call.action.to_owned(),
            call.args.iter().map(|a| (*a).to_owned()).collect(),
            call.state.to_vec(),
        );
        if !self.asked.lock().unwrap().insert(key) {
            self.repeated.fetch_add(1, Ordering::Relaxed);
        }
        assert_eq!(
            call.trigger_args.len(),
            2,
            "from/to come from (triggered ?from ?to)"
        );
        let from = self.index(call.trigger_args[0])?;
        let to = self.index(call.trigger_args[1])?;
        let trips = Fatigue::trips(call.state);
        if let Some((f, t, n)) = &self.refuse
            && call.trigger_args[0] == f
            && call.trigger_args[1] == t
            && trips < *n
        {
            return Ok(Answer {
                feasible: false,
                values: Vec::new(),
                state: Arc::from(call.state.to_vec()),
            });
        }
        let cost = self.office.dist(from, to) * (1.0 + 0.1 * trips as f64);
        Ok(Answer {
            feasible: true,
            values: vec![cost, 0.5],
            state: Arc::from((trips + 1).to_le_bytes().to_vec()),
        })
    }
    fn lower_bound(
        &self,
        _action: &str,
        _args: &[&str],
        trigger_args: &[&str],
    ) -> Result<Option<Vec<f64>>, AttachmentError> {
        let from = self.index(trigger_args[0])?;
        let to = self.index(trigger_args[1])?;
        Ok(Some(vec![self.office.dist(from, to), 0.0]))
    }
    fn dominates(&self, a: &[u8], b: &[u8]) -> Result<Option<bool>, AttachmentError> {
        // Fewer trips means every later trip is cheaper.
        Ok(self
            .use_dominance
            .then(|| Fatigue::trips(a) <= Fatigue::trips(b)))
    }
    fn thread_safe(&self) -> bool {
        self.threads_ok
    }
}

fn solve(att: &Fatigue, heuristic: HeuristicKind, search: SearchKind) -> (f64, u64) {
    let domain_text = std::fs::read_to_string(domain_path("office_attachment.pddl")).unwrap();
    let (domain, problem) = common::parse_checked(&domain_text, &att.office.problem(false));
    let options = Options {
        search,
        heuristic,
        ..Options::default()
    };
    let (_, result) = tmpnav_task::solve(&domain, &problem, Some(att), &options).unwrap();
    match result.outcome {
        Outcome::Solved { plan, .. } => (plan.metric, result.stats.attachment_calls),
        other => panic!("not solved: {other:?}"),
    }
}

fn fatigue_trip(d: f64, before: usize) -> f64 {
    d * (1.0 + 0.1 * before as f64)
}

#[test]
fn fatigue_optimum_equals_brute_force() {
    for seed in 0..12u64 {
        let k = 2 + (seed as usize % 5);
        let att = Fatigue::new(Office::random(seed, k));
        let expected = att.office.brute_force(&fatigue_trip);
        for h in [HeuristicKind::LmCut, HeuristicKind::HMax] {
            let (got, _) = solve(&att, h, SearchKind::AStar);
            assert!(
                (got - expected).abs() < 1e-6,
                "seed {seed} k {k} {h:?}: {got} vs brute force {expected}"
            );
        }
    }
}

#[test]
fn fatigue_differs_from_the_memoryless_optimum_somewhere() {
    // The carried state must matter: on some seed the fatigue optimum is not the
    // distance optimum re-costed (otherwise the test above would prove little).
    let mut differs = false;
    for seed in 0..12u64 {
        let office = Office::random(seed, 2 + (seed as usize % 5));
        let plain = office.brute_force(&|d, _| d);
        let fatigue = office.brute_force(&fatigue_trip);
        if (fatigue - plain).abs() > 1e-6 {
            differs = true;
        }
    }
    assert!(differs);
}

#[test]
fn dominance_and_threads_keep_the_optimum() {
    for seed in 20..26u64 {
        let mut att = Fatigue::new(Office::random(seed, 5));
        let expected = att.office.brute_force(&fatigue_trip);
        att.use_dominance = true;
        att.threads_ok = true;
        let (got, _) = solve(&att, HeuristicKind::LmCut, SearchKind::AStar);
        assert!(
            (got - expected).abs() < 1e-6,
            "seed {seed}: {got} vs {expected}"
        );
    }
}

#[test]
fn anytime_greedy_with_dominance_reaches_the_optimum() {
    // The anytime bound next to attachment dominance and the threaded cache: the first
    // greedy plan may be poor, the search must still end at the brute-force optimum.
    let domain_text = std::fs::read_to_string(domain_path("office_attachment.pddl")).unwrap();
    for seed in 20..26u64 {
        let mut att = Fatigue::new(Office::random(seed, 5));
        att.use_dominance = true;
        att.threads_ok = true;
        let expected = att.office.brute_force(&fatigue_trip);
        let (domain, problem) = common::parse_checked(&domain_text, &att.office.problem(false));
        let options = Options {
            search: SearchKind::Greedy,
            heuristic: HeuristicKind::Ff,
            anytime: true,
            ..Options::default()
        };
        let (_, result) = tmpnav_task::solve(&domain, &problem, Some(&att), &options).unwrap();
        let Outcome::Solved { plan, optimal } = result.outcome else {
            panic!("seed {seed}: {:?}", result.outcome);
        };
        assert!(optimal);
        assert!(
            (plan.metric - expected).abs() < 1e-6,
            "seed {seed}: {} vs {expected}",
            plan.metric
        );
    }
}

#[test]
fn infeasible_answers_prune_only_that_successor() {
    // Refuse the first trip s -> c_first of the optimal order while no trip was made: the
    // planner must find the best plan that does not start with that trip (it may still
    // use the same pair later, from another state).
    for seed in 30..36u64 {
        let office = Office::random(seed, 3);
        let requested = office.requested.clone();
        let mut best_without = f64::INFINITY;
        let mut perms = vec![];
        for &a in &requested {
            for &b in &requested {
                for &c in &requested {
                    if a != b && b != c && a != c {
                        perms.push([a, b, c]);
                    }
                }
            }
        }
        let cost = |p: &[usize; 3]| {
            let mut at = 0;
            let mut total = 0.0;
            for (i, &c) in p.iter().enumerate() {
                total += fatigue_trip(office.dist(at, c), i) + 4.0;
                at = c;
            }
            total + fatigue_trip(office.dist(at, office.lift()), 3)
        };
        let best = perms
            .iter()
            .min_by(|a, b| cost(a).total_cmp(&cost(b)))
            .unwrap();
        let refused = best[0];
        for p in &perms {
            if p[0] != refused {
                best_without = best_without.min(cost(p));
            }
        }
        // Detours through an unrequested cubicle first could also avoid the refusal.
        for x in 1..=9 {
            if requested.contains(&x) {
                continue;
            }
            for p in &perms {
                let mut total = fatigue_trip(office.dist(0, x), 0);
                let mut at = x;
                for (i, &c) in p.iter().enumerate() {
                    total += fatigue_trip(office.dist(at, c), i + 1) + 4.0;
                    at = c;
                }
                total += fatigue_trip(office.dist(at, office.lift()), 4);
                best_without = best_without.min(total);
            }
        }
        let mut att = Fatigue::new(office);
        att.refuse = Some(("s".into(), att.office.names[refused].clone(), 1));
        let (got, _) = solve(&att, HeuristicKind::LmCut, SearchKind::AStar);
        assert!(
            (got - best_without).abs() < 1e-6,
            "seed {seed}: {got} vs {best_without}"
        );
    }
}

#[test]
fn answers_are_cached_by_action_and_state() {
    let att = Fatigue::new(Office::random(7, 4));
    let domain_text = std::fs::read_to_string(domain_path("office_attachment.pddl")).unwrap();
    let (domain, problem) = common::parse_checked(&domain_text, &att.office.problem(false));
    let options = Options {
        heuristic: HeuristicKind::HMax,
        ..Options::default()
    };
    let (_, result) = tmpnav_task::solve(&domain, &problem, Some(&att), &options).unwrap();
    assert!(matches!(result.outcome, Outcome::Solved { .. }));
    // Every call the search made was a distinct (action, state) pair: the same question
    // is never asked twice (the fatigue state, a trip count, recurs on many nodes, so
    // without the cache it would be) ...
    assert_eq!(att.repeated.load(Ordering::Relaxed), 0);
    assert_eq!(
        result.stats.attachment_calls,
        att.calls.load(Ordering::Relaxed)
    );
    // ... and the cache answered some generations.
    assert!(result.stats.cache_hits > 0, "{:?}", result.stats);
    // A second solve with a fresh cache makes exactly as many calls.
    let att2 = Fatigue::new(Office::random(7, 4));
    let (_, calls2) = solve(&att2, HeuristicKind::HMax, SearchKind::AStar);
    assert_eq!(result.stats.attachment_calls, calls2);
}

#[test]
fn greedy_with_attachment_finds_a_plan_no_cheaper_than_optimal() {
    let att = Fatigue::new(Office::random(3, 6));
    let expected = att.office.brute_force(&fatigue_trip);
    let (got, _) = solve(&att, HeuristicKind::Ff, SearchKind::Greedy);
    assert!(got >= expected - 1e-6);
}

#[test]
fn a_non_finite_answer_is_a_fault_not_a_free_move() {
    struct Broken(Vec<String>);
    impl Attachment for Broken {
        fn name(&self) -> &str {
            "broken"
        }
        fn indirect_fluents(&self) -> &[String] {
            &self.0
        }
        fn trigger_fluent(&self) -> &str {
            "triggered"
        }
        fn initial_state(&self) -> Result<AttachmentState, AttachmentError> {
            Ok(Arc::from(Vec::new()))
        }
        fn evaluate(&self, call: &Call<'_>) -> Result<Answer, AttachmentError> {
            Ok(Answer {
                feasible: true,
                values: vec![f64::NAN, 0.0],
                state: Arc::from(call.state.to_vec()),
            })
        }
    }
    let att = Broken(vec!["external".to_owned(), "bound".to_owned()]);
    let office = Office::random(1, 2);
    let domain_text = std::fs::read_to_string(domain_path("office_attachment.pddl")).unwrap();
    let (domain, problem) = common::parse_checked(&domain_text, &office.problem(false));
    let err = tmpnav_task::solve(&domain, &problem, Some(&att), &Options::default()).unwrap_err();
    assert!(err.to_string().contains("non-finite"), "{err}");
}

#[test]
fn statistics_do_not_depend_on_the_thread_count() {
    // Prefetched answers must not count as cache hits, or plan.json differs by machine.
    for seed in 40..43u64 {
        let mut att = Fatigue::new(Office::random(seed, 4));
        att.threads_ok = true;
        let domain_text = std::fs::read_to_string(domain_path("office_attachment.pddl")).unwrap();
        let (domain, problem) = common::parse_checked(&domain_text, &att.office.problem(false));
        let stats_with = |threads: usize| {
            let options = Options {
                threads,
                ..Options::default()
            };
            let (_, result) = tmpnav_task::solve(&domain, &problem, Some(&att), &options).unwrap();
            let s = result.stats;
            (s.expanded, s.generated, s.attachment_calls, s.cache_hits)
        };
        let one = stats_with(1);
        assert!(
            one.3 > 0,
            "seed {seed}: the test needs cache hits to mean anything"
        );
        assert_eq!(one, stats_with(4), "seed {seed}");
    }
}

#[test]
fn misnamed_fluents_are_refused_naming_the_plugins_fluent_and_the_candidates() {
    struct Named(Vec<String>, &'static str);
    impl Attachment for Named {
        fn name(&self) -> &str {
            "third-party"
        }
        fn indirect_fluents(&self) -> &[String] {
            &self.0
        }
        fn trigger_fluent(&self) -> &str {
            self.1
        }
        fn initial_state(&self) -> Result<AttachmentState, AttachmentError> {
            Ok(Arc::from(Vec::new()))
        }
        fn evaluate(&self, call: &Call<'_>) -> Result<Answer, AttachmentError> {
            Ok(Answer {
                feasible: true,
                values: vec![1.0; self.0.len()],
                state: Arc::from(call.state.to_vec()),
            })
        }
    }
    let office = Office::random(1, 2);
    let domain_text = std::fs::read_to_string(domain_path("office_attachment.pddl")).unwrap();
    let (domain, problem) = common::parse_checked(&domain_text, &office.problem(false));
    let names = |v: &[&str]| v.iter().map(|s| (*s).to_owned()).collect::<Vec<_>>();
    let error = |att: &Named| {
        tmpnav_task::solve(&domain, &problem, Some(att), &Options::default())
            .unwrap_err()
            .to_string()
    };
    // A cost fluent named wrong would leave `external` at 0 and never call the plugin.
    let e = error(&Named(names(&["extrnal", "bound"]), "triggered"));
    assert!(
        e.contains("`third-party`") && e.contains("`extrnal`") && e.contains("`external`"),
        "{e}"
    );
    assert!(e.contains("domain.pddl:"), "names the domain: {e}");
    // A trigger named wrong would call the plugin without `from` and `to`.
    let e = error(&Named(names(&["external", "bound"]), "trigered"));
    assert!(e.contains("`trigered`") && e.contains("`triggered`"), "{e}");
    // The planner reads the domain's names lower-cased; a plugin must too.
    let e = error(&Named(names(&["External", "bound"]), "triggered"));
    assert!(e.contains("`External`") && e.contains("`external`"), "{e}");
    // The right names plan, and the plugin is called.
    let att = Named(names(&["external", "bound"]), "triggered");
    let (_, result) =
        tmpnav_task::solve(&domain, &problem, Some(&att), &Options::default()).unwrap();
    assert!(result.stats.attachment_calls > 0);
}

#[test]
fn calls_for_operators_whose_start_fails_are_neither_made_nor_counted_with_threads() {
    // A second way to a cubicle whose duration constraints no duration meets: its start
    // conditions hold, so the successor generator lists it, but its start never applies.
    // The threaded prefetch used to ask the attachment for it anyway and count the call,
    // so the counters differed between one thread and four.
    let base = std::fs::read_to_string(domain_path("office_attachment.pddl")).unwrap();
    let impossible = base
        .split_once("  (:durative-action collect_document")
        .map(|(head, tail)| {
            let goto = &head[head.find("  (:durative-action goto_region").unwrap()..];
            let never = goto.replace("goto_region", "goto_region_never").replace(
                ":duration (= ?duration 100)",
                // Read from a fluent the plan changes, so grounding cannot fold it.
                ":duration (and (>= ?duration 10) (<= ?duration (- 5 (act-cost))))",
            );
            format!("{head}{never}  (:durative-action collect_document{tail}")
        })
        .unwrap();
    let seed = 40u64;
    let mut att = Fatigue::new(Office::random(seed, 3));
    att.threads_ok = true;
    let (domain, problem) = common::parse_checked(&impossible, &att.office.problem(false));
    let stats_with = |threads: usize| {
        let options = Options {
            threads,
            ..Options::default()
        };
        let (_, result) = tmpnav_task::solve(&domain, &problem, Some(&att), &options).unwrap();
        let s = result.stats;
        (s.expanded, s.generated, s.attachment_calls, s.cache_hits)
    };
    let before = att.calls.load(Ordering::SeqCst);
    let one = stats_with(1);
    let calls_one = att.calls.load(Ordering::SeqCst) - before;
    let four = stats_with(4);
    let calls_four = att.calls.load(Ordering::SeqCst) - before - calls_one;
    assert_eq!(one, four, "seed {seed}");
    assert_eq!(calls_one, calls_four, "seed {seed}: calls made");
}
