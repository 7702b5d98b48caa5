//! The PDDL corpus of crates/pddl: every solvable problem is solved, and every plan is
//! accepted by the validator (the code behind `tmpnav validate`) with the metric the
//! planner reported.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::PathBuf;
use tmpnav_task::heuristic::HeuristicKind;
use tmpnav_task::plan_output::format_plan;
use tmpnav_task::search::{Options, Outcome, SearchKind};

fn corpus(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../pddl/tests/corpus")
        .join(rel)
}

fn texts(dir: &str, problem: &str) -> (String, String) {
    (
        std::fs::read_to_string(corpus(&format!("{dir}/domain.pddl"))).unwrap(),
        std::fs::read_to_string(corpus(&format!("{dir}/{problem}.pddl"))).unwrap(),
    )
}

fn load(dir: &str, problem: &str) -> (tmpnav_pddl::Domain, tmpnav_pddl::Problem) {
    let d = std::fs::read_to_string(corpus(&format!("{dir}/domain.pddl"))).unwrap();
    let p = std::fs::read_to_string(corpus(&format!("{dir}/{problem}.pddl"))).unwrap();
    (
        tmpnav_pddl::parse_domain(&d, "domain.pddl").unwrap(),
        tmpnav_pddl::parse_problem(&p, &format!("{problem}.pddl")).unwrap(),
    )
}

/// Solve, then validate the written plan text; returns the metric.
fn solve_and_validate(dir: &str, problem: &str, search: SearchKind, h: HeuristicKind) -> f64 {
    let (domain, prob) = load(dir, problem);
    let options = Options {
        search,
        heuristic: h,
        ..Options::default()
    };
    let (task, result) = tmpnav_task::solve(&domain, &prob, None, &options).unwrap();
    let Outcome::Solved { plan, optimal } = result.outcome else {
        panic!("{dir}/{problem}: not solved: {:?}", result.outcome);
    };
    assert_eq!(
        optimal,
        search == SearchKind::AStar && h != HeuristicKind::Ff
    );
    let text = format_plan(&task, &plan);
    let v = common::validate_lifted(&domain, &prob, &text)
        .unwrap_or_else(|e| panic!("{dir}/{problem}: plan rejected: {e}\n{text}"));
    assert!(
        (v.metric - plan.metric).abs() < 1e-6,
        "{dir}/{problem}: validator metric {} vs planner {}",
        v.metric,
        plan.metric
    );
    assert_eq!(v.actions, plan.steps.len());
    let (d, p) = texts(dir, problem);
    common::dump(&format!("{dir}-{problem}-{search:?}-{h:?}"), &d, &p, &text);
    plan.metric
}

#[test]
fn classical_corpus_is_solved_optimally_and_validates() {
    // Optimal plan lengths, checked by hand (blocks, gripper, logistics p02: load, drive,
    // unload) or by a breadth-first search of logistics p01 written for the domain and
    // sharing no code with the planner (below).
    for (dir, problem, expected) in [
        ("blocks", "p01", 6.0),
        ("blocks", "p02", 10.0),
        ("gripper", "p01", 11.0),
        ("gripper", "p02", 5.0),
        ("logistics", "p01", logistics_optimum("p01") as f64),
        ("logistics", "p02", 3.0),
        // put-in dictionary, move home -> office, take-out paycheck.
        ("adl", "p01", 3.0),
    ] {
        for h in [
            HeuristicKind::LmCut,
            HeuristicKind::HMax,
            HeuristicKind::Blind,
        ] {
            let got = solve_and_validate(dir, problem, SearchKind::AStar, h);
            assert_eq!(got, expected, "{dir}/{problem} with {h:?}");
        }
    }
}

#[test]
fn satisficing_plans_validate_and_are_no_better_than_optimal() {
    for (dir, problem, optimum) in [
        ("blocks", "p02", 10.0),
        ("gripper", "p01", 11.0),
        ("logistics", "p01", 20.0),
    ] {
        for search in [
            SearchKind::Greedy,
            SearchKind::LazyGreedy,
            SearchKind::WeightedAStar,
        ] {
            let got = solve_and_validate(dir, problem, search, HeuristicKind::Ff);
            assert!(got >= optimum, "{dir}/{problem} {search:?}: {got}");
        }
    }
}

#[test]
fn temporal_problem_without_timed_literals_is_solved_and_validates() {
    let lmcut = solve_and_validate("temporal", "p02", SearchKind::AStar, HeuristicKind::LmCut);
    let blind = solve_and_validate("temporal", "p02", SearchKind::AStar, HeuristicKind::Blind);
    assert!((lmcut - blind).abs() < 1e-9, "{lmcut} vs {blind}");
}

#[test]
fn timed_initial_literals_are_refused_clearly() {
    let (domain, prob) = load("temporal", "p01");
    let err = tmpnav_task::solve(&domain, &prob, None, &Options::default()).unwrap_err();
    assert!(
        err.to_string()
            .contains("not supported: timed initial literals"),
        "{err}"
    );
}

#[test]
fn numeric_corpus_is_solved_optimally_and_validates() {
    // p01 (header of the file): refuel once at home for 25, then home -> a -> b -> home
    // burns 37.5 of the 40. p02: both trucks have the fuel they need, nothing is bought.
    for (problem, expected) in [("p01", 25.0), ("p02", 0.0)] {
        for h in [HeuristicKind::LmCut, HeuristicKind::Blind] {
            let got = solve_and_validate("numeric", problem, SearchKind::AStar, h);
            assert!(
                (got - expected).abs() < 1e-9,
                "numeric/{problem} {h:?}: {got}"
            );
        }
    }
}

#[test]
fn a_numeric_dead_end_is_proven_unsolvable() {
    // The old p01 of the corpus: with a 30-unit tank every tour that brings the box from
    // `a` to `b` and the truck home costs at least 35, so no plan exists.
    let text = std::fs::read_to_string(corpus("numeric/p01.pddl"))
        .unwrap()
        .replace("(= (capacity truck) 40)", "(= (capacity truck) 30)");
    let d = std::fs::read_to_string(corpus("numeric/domain.pddl")).unwrap();
    let domain = tmpnav_pddl::parse_domain(&d, "domain.pddl").unwrap();
    let prob = tmpnav_pddl::parse_problem(&text, "p.pddl").unwrap();
    let (_, result) = tmpnav_task::solve(&domain, &prob, None, &Options::default()).unwrap();
    assert!(
        matches!(result.outcome, Outcome::Unsolvable),
        "{:?}",
        result.outcome
    );
}

#[test]
fn office_problems_of_the_workspace_are_solved_and_validate() {
    // domains/office.pddl without a plugin: `external` is 0 in the problems, so only the
    // collections (4 each) cost; the plan must still be a valid office plan.
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let d = std::fs::read_to_string(root.join("domains/office.pddl")).unwrap();
    let domain = tmpnav_pddl::parse_domain(&d, "office.pddl").unwrap();
    for (c, cost) in [("c2", 8.0), ("c4", 16.0), ("c6", 24.0)] {
        let p = std::fs::read_to_string(root.join(format!("domains/office/{c}.pddl"))).unwrap();
        let prob = tmpnav_pddl::parse_problem(&p, "p.pddl").unwrap();
        let (task, result) = tmpnav_task::solve(&domain, &prob, None, &Options::default()).unwrap();
        let Outcome::Solved { plan, .. } = result.outcome else {
            panic!("{c}: {:?}", result.outcome);
        };
        assert_eq!(plan.metric, cost, "{c}");
        let text = format_plan(&task, &plan);
        let v = common::validate_lifted(&domain, &prob, &text).unwrap();
        assert_eq!(v.metric, cost);
    }
}

#[test]
fn every_corpus_problem_is_solved_and_validates_or_refused_as_not_supported() {
    // Walks the corpus so that problems added later are covered too: each is solved
    // (A* with LM-cut) and its plan validated, or refused with "not supported: ...".
    let mut solved = 0;
    for entry in std::fs::read_dir(corpus("")).unwrap() {
        let dir = entry.unwrap().path();
        let name = dir.file_name().unwrap().to_string_lossy().into_owned();
        if !dir.join("domain.pddl").exists() {
            continue; // malformed/ and office/ hold single files, not domain + problems
        }
        for p in std::fs::read_dir(&dir).unwrap() {
            let p = p.unwrap().path();
            let stem = p.file_stem().unwrap().to_string_lossy().into_owned();
            if stem == "domain" || p.extension().is_none_or(|e| e != "pddl") {
                continue;
            }
            let (domain, prob) = load(&name, &stem);
            match tmpnav_task::solve(&domain, &prob, None, &Options::default()) {
                Err(e) => assert!(
                    e.to_string().contains("not supported"),
                    "{name}/{stem}: {e}"
                ),
                Ok(_) => {
                    solve_and_validate(&name, &stem, SearchKind::AStar, HeuristicKind::LmCut);
                    solved += 1;
                }
            }
        }
    }
    assert!(solved >= 10, "only {solved} corpus problems solved");
}

/// The optimal plan length of a logistics problem by breadth-first search over its states,
/// with the domain's six actions written out here by hand: an oracle that shares nothing
/// with the grounding and search under test (only the PDDL reader, for the problem's
/// objects, initial facts and goal).
fn logistics_optimum(problem: &str) -> usize {
    use std::collections::{BTreeMap, HashSet, VecDeque};
    let (_, prob) = load("logistics", problem);
    let name = |t: &tmpnav_pddl::Term| t.name().text.clone();
    let mut of_type: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for o in &prob.objects {
        of_type
            .entry(o.ty.to_string())
            .or_default()
            .push(o.name.text.clone());
    }
    let objects = |ty: &str| of_type.get(ty).cloned().unwrap_or_default();
    let mut city_of: BTreeMap<String, String> = BTreeMap::new();
    // Where each package, truck and airplane is (a place, or a vehicle for a package).
    let mut start: BTreeMap<String, String> = BTreeMap::new();
    for element in &prob.init {
        if let tmpnav_pddl::InitKind::Fact(atom) = &element.kind {
            let args: Vec<String> = atom.args.iter().map(name).collect();
            match atom.predicate.as_str() {
                "in-city" => {
                    city_of.insert(args[0].clone(), args[1].clone());
                }
                "at" | "in" => {
                    start.insert(args[0].clone(), args[1].clone());
                }
                other => panic!("unexpected fact {other}"),
            }
        }
    }
    let mut goal: Vec<(String, String)> = Vec::new();
    let mut collect = |c: &tmpnav_pddl::Condition| match &c.kind {
        tmpnav_pddl::ConditionKind::Atom(a) => goal.push((name(&a.args[0]), name(&a.args[1]))),
        other => panic!("unexpected goal {other:?}"),
    };
    match &prob.goal.kind {
        tmpnav_pddl::ConditionKind::And(parts) => parts.iter().for_each(&mut collect),
        _ => collect(&prob.goal),
    }
    let (packages, trucks, airplanes) = (objects("package"), objects("truck"), objects("airplane"));
    let places: Vec<String> = objects("location")
        .into_iter()
        .chain(objects("airport"))
        .collect();
    let airports = objects("airport");
    let successors = |s: &BTreeMap<String, String>| -> Vec<BTreeMap<String, String>> {
        let mut out = Vec::new();
        let moved = |key: &str, to: &str| {
            let mut next = s.clone();
            next.insert(key.to_owned(), to.to_owned());
            next
        };
        for p in &packages {
            let at = &s[p];
            for v in trucks.iter().chain(&airplanes) {
                if at == v {
                    out.push(moved(p, &s[v])); // unload-truck / unload-airplane
                } else if s[v] == *at {
                    out.push(moved(p, v)); // load-truck / load-airplane
                }
            }
        }
        for t in &trucks {
            let from = &s[t];
            for to in &places {
                if city_of.contains_key(from) && city_of.get(from) == city_of.get(to) {
                    out.push(moved(t, to)); // drive-truck
                }
            }
        }
        for a in &airplanes {
            if airports.contains(&s[a]) {
                for to in &airports {
                    out.push(moved(a, to)); // fly-airplane
                }
            }
        }
        out
    };
    let is_goal = |s: &BTreeMap<String, String>| goal.iter().all(|(o, l)| s.get(o) == Some(l));
    let mut seen = HashSet::new();
    let mut queue = VecDeque::from([(start.clone(), 0usize)]);
    seen.insert(start);
    while let Some((state, depth)) = queue.pop_front() {
        if is_goal(&state) {
            return depth;
        }
        for next in successors(&state) {
            if seen.insert(next.clone()) {
                queue.push_back((next, depth + 1));
            }
        }
    }
    panic!("logistics {problem}: no plan")
}

#[test]
fn logistics_optima_agree_with_breadth_first_search_and_val() {
    // The oracle on the hand-solved p02 (load, drive, unload) ...
    assert_eq!(logistics_optimum("p02"), 3);
    // ... and on p01, where VAL accepts A*'s plan, of the oracle's length.
    let optimum = logistics_optimum("p01");
    let (domain, prob) = load("logistics", "p01");
    let (task, result) = tmpnav_task::solve(&domain, &prob, None, &Options::default()).unwrap();
    let Outcome::Solved { plan, optimal } = result.outcome else {
        panic!("{:?}", result.outcome)
    };
    assert!(optimal);
    assert_eq!(plan.steps.len(), optimum);
    if let Some(bin) = tmpnav_val::require() {
        let (d, p) = texts("logistics", "p01");
        let verdict =
            tmpnav_val::validate_texts(&bin, "logistics-p01", &d, &p, &format_plan(&task, &plan));
        assert!(verdict.valid, "{}", verdict.output);
        assert_eq!(verdict.value, Some(optimum as f64), "{}", verdict.output);
    }
}

/// IPC-2002 instances (copied into crates/pddl/tests/corpus/ipc-2002): greedy best-first
/// search with h_FF solves these quickly, and VAL, the lifted validator and the planner
/// agree on every plan's metric. The metrics read `total-time`; without durative actions
/// VAL counts one time unit per step, and so do the planner and the validator.
#[test]
fn ipc_2002_plans_pass_val_with_the_planners_metric() {
    let bin = tmpnav_val::require();
    for (family, instance) in [
        ("zenotravel-time-automatic", "instance-4"),
        ("zenotravel-numeric-automatic", "instance-4"),
        ("driverlog-numeric-automatic", "instance-5"),
        ("driverlog-time-automatic", "instance-6"),
        ("rovers-time-automatic", "instance-4"),
    ] {
        let dir = format!("ipc-2002/{family}");
        let (d, p) = texts(&dir, instance);
        let (domain, prob) = load(&dir, instance);
        let options = Options {
            search: SearchKind::Greedy,
            heuristic: HeuristicKind::Ff,
            ..Options::default()
        };
        let (task, result) = tmpnav_task::solve(&domain, &prob, None, &options).unwrap();
        let Outcome::Solved { plan, .. } = result.outcome else {
            panic!("{family} {instance}: {:?}", result.outcome)
        };
        let text = format_plan(&task, &plan);
        let ours = common::validate_lifted(&domain, &prob, &text)
            .unwrap_or_else(|e| panic!("{family} {instance}: {e}\n{text}"));
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-3 * a.abs().max(1.0);
        assert!(
            close(ours.metric, plan.metric),
            "{family} {instance}: {} vs {}",
            ours.metric,
            plan.metric
        );
        if let Some(bin) = &bin {
            let verdict =
                tmpnav_val::validate_texts(bin, &format!("{family}-{instance}"), &d, &p, &text);
            assert!(verdict.valid, "{family} {instance}: {}", verdict.output);
            let value = verdict.value.unwrap();
            assert!(
                close(value, plan.metric),
                "{family} {instance}: VAL {value}, planner {}",
                plan.metric
            );
        }
    }
}
