//! The office domain of the paper (Fig. 2) and its problems.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use tmpnav_pddl::*;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap()
}

const VERBATIM: &str = "crates/pddl/tests/corpus/office/fig2-verbatim.pddl";

#[test]
fn office_domain_parses_and_declares_what_the_figure_uses() {
    let domain = parse_domain(&read("domains/office.pddl"), "office.pddl")
        .unwrap_or_else(|d| panic!("{}", d.render()));
    assert_eq!(domain.name.as_str(), "office");
    let actions: Vec<&str> = domain.actions.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(
        actions,
        [
            "goto_region",
            "collect_document",
            "goto_lift",
            "prepare_delivery"
        ]
    );
    assert!(domain.actions.iter().all(Action::is_durative));
    for p in ["robot_in", "collected", "reached"] {
        assert!(domain.predicate(p).is_some(), "{p}");
    }
    for f in [
        "get",
        "act-cost",
        "goal-trace",
        "external",
        "bound",
        "triggered",
        "prepared",
    ] {
        assert!(domain.function(f).is_some(), "{f}");
    }
    let goto = domain.action("goto_region").unwrap();
    let ActionBody::Durative { duration, .. } = &goto.body else {
        panic!("goto_region is durative")
    };
    assert_eq!(duration.len(), 1);
    assert_eq!(duration[0].op, CompareOp::Eq);
    assert_eq!(duration[0].value.kind, NumExprKind::Number(100.0));
    let diags = check_domain(&domain);
    assert!(diags.is_empty(), "{}", diags.render());
}

/// The three actions in office.pddl are the figure's text with exactly the two missing
/// `)` restored: nothing else changed.
#[test]
fn office_domain_holds_the_figure_with_only_two_parentheses_added() {
    let verbatim = read(VERBATIM);
    let office = read("domains/office.pddl");
    let begin = office.find(";; --- Fig. 2 begins").unwrap();
    let begin = begin + office[begin..].find("\n\n").unwrap() + 1;
    let end = office.find(";; --- Fig. 2 ends.").unwrap();
    let restored = &office[begin..end];
    let expected = verbatim
        .replacen("(bound))))\n", "(bound)))))\n", 1)
        .replacen("(external))))\n", "(external)))))\n", 1);
    assert_eq!(restored, expected);
    assert_eq!(
        restored.matches(')').count(),
        verbatim.matches(')').count() + 2
    );
}

#[test]
fn verbatim_figure_reports_the_unclosed_goto_region() {
    let err = parse_domain(&read(VERBATIM), "fig2.pddl").unwrap_err();
    let records = err.records();
    assert_eq!(records.len(), 1);
    let r = &records[0];
    assert_eq!((r.line, r.column), (2, 1));
    assert_eq!(
        r.message,
        "unclosed parenthesis: the `(` of `(:durative-action goto_region` is never closed"
    );
    let rendered = err.render();
    assert!(rendered.contains("fig2.pddl:2:1"), "{rendered}");
    assert!(
        rendered.contains("(:durative-action collect_document"),
        "{rendered}"
    );
}

#[test]
fn office_problems_parse_and_check() {
    let domain = parse_domain(&read("domains/office.pddl"), "office.pddl").unwrap();
    for (stem, requested) in [("c2", 2usize), ("c4", 4), ("c6", 6), ("c9", 9)] {
        let file = format!("domains/office/{stem}.pddl");
        let problem =
            parse_problem(&read(&file), &file).unwrap_or_else(|d| panic!("{}", d.render()));
        let diags = check_problem(&domain, &problem);
        assert!(diags.is_empty(), "{}", diags.render());
        let wanted = problem
            .init
            .iter()
            .filter(|i| {
                matches!(&i.kind, InitKind::Value(f, v) if f.function.as_str() == "get" && *v == 1.0)
            })
            .count();
        assert_eq!(wanted, requested, "{stem}");
        let metric = problem.metric.as_ref().unwrap();
        assert_eq!(metric.optimization, Optimization::Minimize);
        assert!(
            matches!(&metric.expr.kind, NumExprKind::Fluent(f) if f.function.as_str() == "act-cost")
        );
    }
    // c4 is the paper's set.
    let c4 = parse_problem(&read("domains/office/c4.pddl"), "c4").unwrap();
    let mut set: Vec<String> = c4
        .init
        .iter()
        .filter_map(|i| match &i.kind {
            InitKind::Value(f, v) if f.function.as_str() == "get" && *v == 1.0 => {
                Some(f.args[0].name().text.clone())
            }
            _ => None,
        })
        .collect();
    set.sort();
    assert_eq!(set, ["c3", "c4", "c6", "c9"]);
}
