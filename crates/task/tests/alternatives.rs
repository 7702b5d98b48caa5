//! Actions with several outcomes (ABI 1.1 alternatives): a hand-written "pacing"
//! attachment answers every trip with two alternatives, fast (cheap now, tiring: every
//! later trip costs more) and slow (dearer now, not tiring). The search must make both
//! successors and find the optimum over visiting orders × paces, which a brute force
//! written here (sharing no code with the search) computes; the plan must record which
//! pace each trip took.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{Office, domain_path};
use std::sync::Arc;
use tmpnav_task::attachment::{
    Alternative, Alternatives, Answer, Attachment, AttachmentError, AttachmentState, Call, Request,
};
use tmpnav_task::heuristic::HeuristicKind;
use tmpnav_task::search::{Options, Outcome, Plan, SearchKind};
use tmpnav_task::task::Task;

/// Fatigue added by a fast trip.
const FAST_TIRES: u32 = 2;
/// Extra cost per unit of fatigue, per metre.
const PER_FATIGUE: f64 = 0.2;
/// The slow pace's cost factor over the fast one at equal fatigue.
const SLOW_EXTRA: f64 = 0.3;

/// What a trip of `d` metres costs at `fatigue`, fast or slow, and the fatigue after it.
fn pace(d: f64, fatigue: u32, fast: bool) -> (f64, u32) {
    let tired = 1.0 + PER_FATIGUE * fatigue as f64;
    if fast {
        (d * tired, fatigue + FAST_TIRES)
    } else {
        (d * (tired + SLOW_EXTRA), fatigue)
    }
}

/// How the attachment hands out its alternatives.
#[derive(Clone, Copy, PartialEq)]
enum Offer {
    /// Both paces in one complete answer set.
    Both,
    /// Only fast (the single-outcome attachment a 1.0 plugin would be).
    FastOnly,
    /// Only slow.
    SlowOnly,
    /// One pace per answer set, cheapest first, honouring the request's floor: the
    /// planner has to ask again to get the other.
    Paged,
}

struct Pacing {
    office: Office,
    indirect: Vec<String>,
    offer: Offer,
    dominance: bool,
    threads: bool,
}

impl Pacing {
    fn new(office: Office, offer: Offer) -> Pacing {
        Pacing {
            office,
            indirect: vec!["external".to_owned(), "bound".to_owned()],
            offer,
            dominance: false,
            threads: false,
        }
    }

    fn index(&self, name: &str) -> Result<usize, AttachmentError> {
        self.office
            .names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| AttachmentError {
                attachment: "pacing".into(),
                call: "evaluate_alternatives".into(),
                message: format!("unknown region {name}"),
            })
    }

    fn fatigue(state: &[u8]) -> u32 {
        u32::from_le_bytes(state[..4].try_into().unwrap())
    }

    /// Both paces from this call's state: (fast, slow).
    fn paces(&self, call: &Call<'_>) -> Result<[Alternative; 2], AttachmentError> {
        let from = self.index(call.trigger_args[0])?;
        let to = self.index(call.trigger_args[1])?;
        let d = self.office.dist(from, to);
        let fatigue = Pacing::fatigue(call.state);
        Ok([true, false].map(|fast| {
            let (cost, after) = pace(d, fatigue, fast);
            Alternative {
                feasible: true,
                values: vec![cost, 0.0],
                state: Arc::from(after.to_le_bytes().to_vec()),
                motion_plan: None,
            }
        }))
    }
}

impl Attachment for Pacing {
    fn name(&self) -> &str {
        "pacing"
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
    fn evaluate(&self, _call: &Call<'_>) -> Result<Answer, AttachmentError> {
        // The search asks evaluate_alternatives; this would hide the second outcome.
        panic!("the search must ask evaluate_alternatives, not evaluate");
    }
    fn evaluate_alternatives(
        &self,
        call: &Call<'_>,
        request: &Request,
    ) -> Result<Alternatives, AttachmentError> {
        // The request weighs (external) 1 and (bound) 0: the domain's cost is
        // (increase (act-cost) (external)).
        assert_eq!(request.cost_weights, [1.0, 0.0]);
        let [fast, slow] = self.paces(call)?;
        let complete = |items| Alternatives {
            items,
            omitted_bound: f64::INFINITY,
            complete: true,
        };
        Ok(match self.offer {
            Offer::Both => complete(vec![fast, slow]),
            Offer::FastOnly => complete(vec![fast]),
            Offer::SlowOnly => complete(vec![slow]),
            Offer::Paged => {
                let mut by_cost = [fast, slow];
                by_cost.sort_by(|a, b| {
                    request
                        .weighted_cost(&a.values)
                        .total_cmp(&request.weighted_cost(&b.values))
                });
                let [cheap, dear] = by_cost;
                let dear_cost = request.weighted_cost(&dear.values);
                if request.floor < dear_cost && request.weighted_cost(&cheap.values) < dear_cost {
                    // The cheaper one now; the dearer one on the next request.
                    Alternatives {
                        items: vec![cheap],
                        omitted_bound: dear_cost,
                        complete: false,
                    }
                } else if request.floor <= dear_cost {
                    // Asked from the dearer one's cost (or a tie): the rest.
                    complete(if request.floor <= request.weighted_cost(&cheap.values) {
                        vec![cheap, dear]
                    } else {
                        vec![dear]
                    })
                } else {
                    complete(Vec::new())
                }
            }
        })
    }
    fn lower_bound(
        &self,
        _action: &str,
        _args: &[&str],
        trigger_args: &[&str],
    ) -> Result<Option<Vec<f64>>, AttachmentError> {
        // A fast trip without fatigue is the cheapest either pace can be.
        let d = self
            .office
            .dist(self.index(trigger_args[0])?, self.index(trigger_args[1])?);
        Ok(Some(vec![d, 0.0]))
    }
    fn dominates(&self, a: &[u8], b: &[u8]) -> Result<Option<bool>, AttachmentError> {
        // Less fatigue makes every later trip, at either pace, no dearer.
        Ok(self
            .dominance
            .then(|| Pacing::fatigue(a) <= Pacing::fatigue(b)))
    }
    fn thread_safe(&self) -> bool {
        self.threads
    }
}

/// The optimum by brute force over visiting orders of the requested cubicles and a pace
/// per trip (the lift trip included). Detours through other cubicles never help: a trip's
/// cost is its length times a factor that fatigue only raises, so by the triangle
/// inequality a detour costs at least the direct trip and tires no less. `paces` are the
/// paces allowed.
fn brute_force(office: &Office, paces: &[bool]) -> f64 {
    fn orders(rest: &mut Vec<usize>, prefix: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        if rest.is_empty() {
            out.push(prefix.clone());
        }
        for i in 0..rest.len() {
            let c = rest.remove(i);
            prefix.push(c);
            orders(rest, prefix, out);
            prefix.pop();
            rest.insert(i, c);
        }
    }
    let mut all = Vec::new();
    orders(&mut office.requested.clone(), &mut Vec::new(), &mut all);
    let mut best = f64::INFINITY;
    for order in all {
        let mut stops = order.clone();
        stops.push(office.lift());
        let trips = stops.len();
        let choices = paces.len().pow(trips as u32);
        for mut choice in 0..choices {
            let (mut at, mut fatigue, mut total) = (0usize, 0u32, 0.0);
            for &stop in &stops {
                let fast = paces[choice % paces.len()];
                choice /= paces.len();
                let (cost, after) = pace(office.dist(at, stop), fatigue, fast);
                total += cost;
                fatigue = after;
                at = stop;
            }
            best = best.min(total + 4.0 * order.len() as f64);
        }
    }
    best
}

fn solve(att: &Pacing, search: SearchKind, heuristic: HeuristicKind) -> (Plan, bool, u64) {
    let (_, plan, optimal, most) = solve_task(att, search, heuristic);
    (plan, optimal, most)
}

fn solve_task(
    att: &Pacing,
    search: SearchKind,
    heuristic: HeuristicKind,
) -> (Task, Plan, bool, u64) {
    let domain_text = std::fs::read_to_string(domain_path("office_attachment.pddl")).unwrap();
    let (domain, problem) = common::parse_checked(&domain_text, &att.office.problem(false));
    let options = Options {
        search,
        heuristic,
        threads: if att.threads { 4 } else { 1 },
        ..Options::default()
    };
    let (task, result) = tmpnav_task::solve(&domain, &problem, Some(att), &options).unwrap();
    match result.outcome {
        Outcome::Solved { plan, optimal } => {
            let s = &result.stats;
            // The histogram counts every call once, and its feasible alternatives add up.
            assert_eq!(
                s.alternatives_per_call.iter().sum::<u64>(),
                s.attachment_calls
            );
            let weighted: u64 = (0..)
                .zip(&s.alternatives_per_call)
                .map(|(n, c)| n * c)
                .sum();
            assert_eq!(weighted, s.alternatives);
            (task, plan, optimal, s.max_alternatives)
        }
        other => panic!("not solved: {other:?}"),
    }
}

#[test]
fn every_alternative_is_a_successor_and_a_star_is_optimal_over_them() {
    for seed in 0..10u64 {
        let k = 2 + (seed as usize % 3);
        let office = Office::random(seed, k);
        let expected = brute_force(&office, &[true, false]);
        let mut att = Pacing::new(office, Offer::Both);
        for (dominance, threads) in [(false, false), (true, false), (true, true)] {
            att.dominance = dominance;
            att.threads = threads;
            for heuristic in [HeuristicKind::LmCut, HeuristicKind::HMax] {
                let (task, plan, optimal, most) = solve_task(&att, SearchKind::AStar, heuristic);
                assert!(optimal);
                assert_eq!(most, 2, "two feasible alternatives per call");
                assert_eq!(
                    median_of(&att, heuristic),
                    Some(2),
                    "every call answers both paces"
                );
                assert!(
                    (plan.metric - expected).abs() < 1e-6,
                    "seed {seed} k {k} {heuristic:?} dominance {dominance} threads {threads}: \
                     {} vs brute force {expected}",
                    plan.metric
                );
                check_recorded_alternatives(&att, &task, &plan);
            }
        }
    }
}

/// The median number of feasible alternatives per call of an A* run.
fn median_of(att: &Pacing, heuristic: HeuristicKind) -> Option<u64> {
    let domain_text = std::fs::read_to_string(domain_path("office_attachment.pddl")).unwrap();
    let (domain, problem) = common::parse_checked(&domain_text, &att.office.problem(false));
    let options = Options {
        heuristic,
        threads: 1,
        ..Options::default()
    };
    let (_, result) = tmpnav_task::solve(&domain, &problem, Some(att), &options).unwrap();
    result.stats.median_alternatives()
}

/// Every navigation step records the alternative it took, and that alternative, asked
/// again from the step's state, has the step's values; the pace it names is the one the
/// values say (fast and slow never cost the same on a trip of positive length).
fn check_recorded_alternatives(att: &Pacing, task: &Task, plan: &Plan) {
    let mut navigations = 0;
    for step in &plan.steps {
        let op = &task.operators[step.op];
        let (Some(state), Some(values)) = (&step.attachment_state, &step.indirect_values) else {
            assert_eq!(step.alternative, None);
            continue;
        };
        navigations += 1;
        let index = step
            .alternative
            .expect("a navigation step records its alternative");
        let trigger = op.attachment_trigger.unwrap();
        let trigger_args: Vec<&str> = task.triggers[trigger]
            .args
            .iter()
            .map(String::as_str)
            .collect();
        let args: Vec<&str> = op.args.iter().map(String::as_str).collect();
        let call = Call {
            action: &op.name,
            args: &args,
            trigger_args: &trigger_args,
            state,
            is_heuristic: false,
        };
        let again = att
            .evaluate_alternatives(&call, &Request::everything(vec![1.0, 0.0]))
            .unwrap();
        assert_eq!(&again.items[index].values, values, "{}", op.display_name());
        let [fast, slow] = att.paces(&call).unwrap();
        let taken = if index == 0 { fast } else { slow };
        assert_eq!(&taken.values, values);
    }
    assert!(navigations >= 2);
}

#[test]
fn the_choice_between_paces_matters() {
    // Somewhere the optimum over both paces is below the optimum with either alone (the
    // test above would otherwise prove little), and a search offered one pace finds that
    // pace's optimum.
    let mut below_both = false;
    for seed in 0..10u64 {
        let office = Office::random(seed, 2 + (seed as usize % 3));
        let both = brute_force(&office, &[true, false]);
        let fast = brute_force(&office, &[true]);
        let slow = brute_force(&office, &[false]);
        assert!(both <= fast.min(slow) + 1e-9);
        below_both |= both < fast.min(slow) - 1e-6;
        if seed < 3 {
            for (offer, expected) in [(Offer::FastOnly, fast), (Offer::SlowOnly, slow)] {
                let att = Pacing::new(Office::random(seed, 2 + (seed as usize % 3)), offer);
                let (plan, _, most) = solve(&att, SearchKind::AStar, HeuristicKind::LmCut);
                assert_eq!(most, 1);
                assert_eq!(median_of(&att, HeuristicKind::LmCut), Some(1));
                assert!((plan.metric - expected).abs() < 1e-6);
            }
        }
    }
    assert!(below_both);
}

#[test]
fn alternatives_handed_out_a_page_at_a_time_are_all_gathered() {
    for seed in 0..6u64 {
        let office = Office::random(seed, 2 + (seed as usize % 3));
        let expected = brute_force(&office, &[true, false]);
        let att = Pacing::new(office, Offer::Paged);
        let (plan, optimal, most) = solve(&att, SearchKind::AStar, HeuristicKind::LmCut);
        assert!(optimal);
        assert_eq!(most, 2, "both pages gathered");
        assert!(
            (plan.metric - expected).abs() < 1e-6,
            "seed {seed}: {} vs {expected}",
            plan.metric
        );
    }
}

#[test]
fn weighted_a_star_and_anytime_greedy_stay_within_their_promises() {
    let domain_text = std::fs::read_to_string(domain_path("office_attachment.pddl")).unwrap();
    for seed in 0..4u64 {
        let office = Office::random(seed, 3);
        let expected = brute_force(&office, &[true, false]);
        let att = Pacing::new(office, Offer::Both);
        let (plan, _, _) = solve(&att, SearchKind::WeightedAStar, HeuristicKind::LmCut);
        assert!(plan.metric >= expected - 1e-6);
        assert!(plan.metric <= 2.0 * expected + 1e-6, "weight 2");
        let (domain, problem) = common::parse_checked(&domain_text, &att.office.problem(false));
        let options = Options {
            search: SearchKind::Greedy,
            heuristic: HeuristicKind::Ff,
            anytime: true,
            threads: 1,
            ..Options::default()
        };
        let (_, result) = tmpnav_task::solve(&domain, &problem, Some(&att), &options).unwrap();
        let Outcome::Solved { plan, optimal } = result.outcome else {
            panic!("seed {seed}: {:?}", result.outcome);
        };
        assert!(optimal);
        assert!((plan.metric - expected).abs() < 1e-6);
    }
}

#[test]
fn a_paging_promise_broken_is_an_error_not_a_partial_answer() {
    struct Stuck(Vec<String>);
    impl Attachment for Stuck {
        fn name(&self) -> &str {
            "stuck"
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
        fn evaluate(&self, _call: &Call<'_>) -> Result<Answer, AttachmentError> {
            unreachable!("asked through evaluate_alternatives")
        }
        fn evaluate_alternatives(
            &self,
            _call: &Call<'_>,
            request: &Request,
        ) -> Result<Alternatives, AttachmentError> {
            // Always more to come, never above the floor it was asked from.
            Ok(Alternatives {
                items: Vec::new(),
                omitted_bound: request.floor,
                complete: false,
            })
        }
    }
    let att = Stuck(vec!["external".to_owned(), "bound".to_owned()]);
    let office = Office::random(1, 2);
    let domain_text = std::fs::read_to_string(domain_path("office_attachment.pddl")).unwrap();
    let (domain, problem) = common::parse_checked(&domain_text, &office.problem(false));
    let error = tmpnav_task::solve(&domain, &problem, Some(&att), &Options::default())
        .unwrap_err()
        .to_string();
    assert_eq!(
        error,
        "attachment `stuck` failed in `evaluate_alternatives`: left alternatives out with \
         omitted_bound 0, not above the floor 0 it was asked from: asking again would not \
         progress"
    );
}

#[test]
fn dominance_is_asked_only_within_a_dominance_key() {
    // Fatigue below 4 and from 4 up are two classes: a search that compared across them
    // would ask `dominates` for states of different keys, which this attachment records.
    struct Classed {
        inner: Pacing,
        across: std::sync::atomic::AtomicU64,
        asked: std::sync::atomic::AtomicU64,
    }
    fn class(state: &[u8]) -> Vec<u8> {
        vec![u8::from(Pacing::fatigue(state) >= 4)]
    }
    impl Attachment for Classed {
        fn name(&self) -> &str {
            "classed"
        }
        fn indirect_fluents(&self) -> &[String] {
            self.inner.indirect_fluents()
        }
        fn trigger_fluent(&self) -> &str {
            "triggered"
        }
        fn initial_state(&self) -> Result<AttachmentState, AttachmentError> {
            self.inner.initial_state()
        }
        fn evaluate(&self, call: &Call<'_>) -> Result<Answer, AttachmentError> {
            self.inner.evaluate(call)
        }
        fn evaluate_alternatives(
            &self,
            call: &Call<'_>,
            request: &Request,
        ) -> Result<Alternatives, AttachmentError> {
            self.inner.evaluate_alternatives(call, request)
        }
        fn lower_bound(
            &self,
            action: &str,
            args: &[&str],
            trigger_args: &[&str],
        ) -> Result<Option<Vec<f64>>, AttachmentError> {
            self.inner.lower_bound(action, args, trigger_args)
        }
        fn dominance_key(&self, state: &[u8]) -> Result<Vec<u8>, AttachmentError> {
            Ok(class(state))
        }
        fn dominates(&self, a: &[u8], b: &[u8]) -> Result<Option<bool>, AttachmentError> {
            use std::sync::atomic::Ordering::Relaxed;
            self.asked.fetch_add(1, Relaxed);
            if class(a) != class(b) {
                self.across.fetch_add(1, Relaxed);
            }
            // Sound within a class (less fatigue is never worse); never yes across.
            Ok(Some(
                class(a) == class(b) && Pacing::fatigue(a) <= Pacing::fatigue(b),
            ))
        }
    }
    let domain_text = std::fs::read_to_string(domain_path("office_attachment.pddl")).unwrap();
    let mut pruned = 0;
    for seed in 0..6u64 {
        let office = Office::random(seed, 3);
        let expected = brute_force(&office, &[true, false]);
        let att = Classed {
            inner: Pacing::new(office, Offer::Both),
            across: Default::default(),
            asked: Default::default(),
        };
        let (domain, problem) =
            common::parse_checked(&domain_text, &att.inner.office.problem(false));
        let options = Options {
            threads: 1,
            ..Options::default()
        };
        let (_, result) = tmpnav_task::solve(&domain, &problem, Some(&att), &options).unwrap();
        let Outcome::Solved { plan, optimal } = result.outcome else {
            panic!("seed {seed}: {:?}", result.outcome);
        };
        assert!(optimal);
        assert!((plan.metric - expected).abs() < 1e-6, "seed {seed}");
        use std::sync::atomic::Ordering::Relaxed;
        assert!(
            att.asked.load(Relaxed) > 0,
            "seed {seed}: dominance was asked"
        );
        assert_eq!(
            att.across.load(Relaxed),
            0,
            "seed {seed}: only within a class"
        );
        pruned += result.stats.pruned_dominated;
    }
    assert!(pruned > 0);
}
