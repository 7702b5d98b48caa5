//! The corpus: every well-formed domain and problem parses and checks without a single
//! diagnostic; every malformed file gives exactly the diagnostic written in its header.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use tmpnav_pddl::*;

/// The well-formed families, each a `domain.pddl` with problems beside it.
const FAMILIES: [&str; 6] = [
    "blocks",
    "gripper",
    "logistics",
    "adl",
    "numeric",
    "temporal",
];

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus")
}

fn sorted_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "pddl"))
        .collect();
    files.sort();
    files
}

fn load_domain(path: &Path) -> Domain {
    let text = std::fs::read_to_string(path).unwrap();
    parse_domain(&text, &path.display().to_string()).unwrap_or_else(|d| panic!("{}", d.render()))
}

#[test]
fn well_formed_corpus_is_clean() {
    let mut checked = 0;
    for family in FAMILIES {
        let dir = corpus().join(family);
        let domain = load_domain(&dir.join("domain.pddl"));
        let diags = check_domain(&domain);
        assert!(diags.is_empty(), "{family}: {}", diags.render());
        let problems: Vec<PathBuf> = sorted_files(&dir)
            .into_iter()
            .filter(|p| p.file_name().unwrap() != "domain.pddl")
            .collect();
        assert!(!problems.is_empty(), "{family} has no problems");
        for path in problems {
            let text = std::fs::read_to_string(&path).unwrap();
            let problem = parse_problem(&text, &path.display().to_string())
                .unwrap_or_else(|d| panic!("{}", d.render()));
            let diags = check_problem(&domain, &problem);
            assert!(diags.is_empty(), "{}", diags.render());
            checked += 1;
        }
    }
    assert!(checked >= 10);
}

/// IPC-2002's temporal and numeric domains (instances 4-8, copied from the competition's
/// files), which nobody on the team wrote: all parse and check without an error. They
/// write 0-ary functions without parentheses (`(increase total-fuel-used 3)`), as
/// PDDL 2.1's grammar allows for an f-head.
#[test]
fn ipc_2002_corpus_parses_and_checks() {
    let root = corpus().join("ipc-2002");
    let mut families: Vec<PathBuf> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    families.sort();
    assert_eq!(families.len(), 10);
    let mut checked = 0;
    for dir in families {
        let domain = load_domain(&dir.join("domain.pddl"));
        let diags = check_domain(&domain);
        assert!(!diags.has_errors(), "{}", diags.render());
        for path in sorted_files(&dir) {
            if path.file_name().unwrap() == "domain.pddl" {
                continue;
            }
            let text = std::fs::read_to_string(&path).unwrap();
            let problem = parse_problem(&text, &path.display().to_string())
                .unwrap_or_else(|d| panic!("{}", d.render()));
            let diags = check_problem(&domain, &problem);
            assert!(!diags.has_errors(), "{}", diags.render());
            checked += 1;
        }
    }
    assert_eq!(checked, 50);
}

/// Bare f-heads stand wherever an f-head may: an update's target, a numeric expression,
/// an initial value, the metric, and either side of `=` (where a bare name that is a
/// 0-ary function makes it a comparison, not object equality).
#[test]
fn bare_function_heads_are_function_references() {
    let domain = parse_domain(
        "(define (domain d) (:requirements :numeric-fluents)
           (:functions (fuel) (spent) (limit))
           (:action burn :parameters ()
             :precondition (and (> fuel 1) (= spent limit))
             :effect (and (decrease fuel 1) (increase spent (* 2 fuel)))))",
        "d.pddl",
    )
    .unwrap_or_else(|d| panic!("{}", d.render()));
    assert!(check_domain(&domain).is_empty());
    let ActionBody::Instant {
        precondition,
        effect,
    } = &domain.actions[0].body
    else {
        panic!("an instantaneous action")
    };
    let Some(ConditionKind::And(parts)) = precondition.as_ref().map(|c| &c.kind) else {
        panic!("a conjunction")
    };
    assert!(matches!(
        parts[1].kind,
        ConditionKind::Compare(CompareOp::Eq, ..)
    ));
    let Some(EffectKind::And(effects)) = effect.as_ref().map(|e| &e.kind) else {
        panic!("a conjunction")
    };
    let EffectKind::Update(AssignOp::Decrease, target, _) = &effects[0].kind else {
        panic!("an update")
    };
    assert_eq!(target.function.as_str(), "fuel");
    assert!(target.args.is_empty());
    let problem = parse_problem(
        "(define (problem p) (:domain d) (:init (= fuel 3) (= spent 0) (= (limit) 0))
           (:goal (< fuel 2)) (:metric minimize spent))",
        "p.pddl",
    )
    .unwrap_or_else(|d| panic!("{}", d.render()));
    assert!(check_problem(&domain, &problem).is_empty());
    // A bare name that is no function is reported as one.
    let bad = parse_domain(
        "(define (domain d) (:requirements :numeric-fluents) (:functions (fuel))
           (:action a :parameters () :effect (increase fuels 1)))",
        "d.pddl",
    )
    .unwrap();
    let diags = check_domain(&bad);
    assert!(diags.has_errors());
    assert!(diags.render().contains("fuels"), "{}", diags.render());
}

/// The header of a malformed file:
/// `; expect: error 7:14 predicate `holding` is not declared in this domain` and, for a
/// problem file, `; domain: blocks/domain.pddl` (relative to the corpus).
struct Expectation {
    severity: Severity,
    line: usize,
    column: usize,
    message: String,
    domain: Option<PathBuf>,
}

fn expectation(path: &Path, text: &str) -> Expectation {
    let mut expect = None;
    let mut domain = None;
    for line in text.lines().take_while(|l| l.starts_with(';')) {
        if let Some(rest) = line.strip_prefix("; expect: ") {
            let (severity, rest) = rest.split_once(' ').unwrap();
            let (position, message) = rest.split_once(' ').unwrap();
            let (l, c) = position.split_once(':').unwrap();
            let severity = match severity {
                "error" => Severity::Error,
                "warning" => Severity::Warning,
                other => panic!("{}: bad severity {other}", path.display()),
            };
            expect = Some((
                severity,
                l.parse().unwrap(),
                c.parse().unwrap(),
                message.to_owned(),
            ));
        } else if let Some(rest) = line.strip_prefix("; domain: ") {
            domain = Some(corpus().join(rest.trim()));
        }
    }
    let (severity, line, column, message) =
        expect.unwrap_or_else(|| panic!("{} has no `; expect:` header", path.display()));
    Expectation {
        severity,
        line,
        column,
        message,
        domain,
    }
}

/// All diagnostics of a file: parse errors, or else check errors and warnings.
fn diagnose(path: &Path, text: &str, domain: Option<&Path>) -> Diagnostics {
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    match domain {
        None => match parse_domain(text, &name) {
            Err(d) => d,
            Ok(domain) => check_domain(&domain),
        },
        Some(domain_path) => {
            let domain = load_domain(domain_path);
            match parse_problem(text, &name) {
                Err(d) => d,
                Ok(problem) => check_problem(&domain, &problem),
            }
        }
    }
}

#[test]
fn malformed_files_give_their_expected_diagnostic() {
    let files = sorted_files(&corpus().join("malformed"));
    assert!(files.len() >= 25, "only {} malformed files", files.len());
    let mut failures = Vec::new();
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        let want = expectation(path, &text);
        let diags = diagnose(path, &text, want.domain.as_deref());
        let records = diags.records();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let expected = DiagnosticRecord {
            file: name.clone(),
            line: want.line,
            column: want.column,
            severity: want.severity,
            message: want.message.clone(),
        };
        if records.first() != Some(&expected) {
            failures.push(format!(
                "{name}:\n  expected {}:{} {:?} {}\n  got      {}",
                want.line,
                want.column,
                want.severity,
                want.message,
                records
                    .iter()
                    .map(|r| format!("{}:{} {:?} {}", r.line, r.column, r.severity, r.message))
                    .collect::<Vec<_>>()
                    .join("\n           ")
            ));
            continue;
        }
        // A file meant to show a warning must have nothing worse.
        if want.severity == Severity::Warning {
            assert!(!diags.has_errors(), "{name}: {}", diags.render());
        }
        // The rendering names the position and shows a caret.
        let rendered = diags.render();
        assert!(
            rendered.contains(&format!("{name}:{}:{}", want.line, want.column)),
            "{rendered}"
        );
        assert!(rendered.contains('^'), "{rendered}");
        let colored = diags.render_ansi();
        assert!(colored.contains("\u{1b}["), "{colored}");
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Cross-check with an independent reader: VAL accepts every well-formed corpus file, the
/// office domain and the IPC-2002 instances without errors. VAL must be installed
/// (`cargo xtask test` installs it; see `tmpnav-val`).
#[test]
fn val_accepts_the_well_formed_corpus() {
    let Some(bin) = tmpnav_val::require() else {
        return;
    };
    let parser = bin.join("Parser");
    let mut pairs: Vec<(PathBuf, PathBuf)> = Vec::new();
    for family in FAMILIES {
        let dir = corpus().join(family);
        for p in sorted_files(&dir) {
            if p.file_name().unwrap() != "domain.pddl" {
                pairs.push((dir.join("domain.pddl"), p));
            }
        }
    }
    let ipc = corpus().join("ipc-2002");
    for family in std::fs::read_dir(&ipc).unwrap() {
        let dir = family.unwrap().path();
        if dir.is_dir() {
            for p in sorted_files(&dir) {
                if p.file_name().unwrap() != "domain.pddl" {
                    pairs.push((dir.join("domain.pddl"), p));
                }
            }
        }
    }
    assert!(pairs.len() >= 60, "{} pairs", pairs.len());
    let office = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../domains");
    for stem in ["c2", "c4", "c6", "c9"] {
        pairs.push((
            office.join("office.pddl"),
            office.join(format!("office/{stem}.pddl")),
        ));
    }
    for (domain, problem) in pairs {
        let out = std::process::Command::new(&parser)
            .env("LD_LIBRARY_PATH", parser.parent().unwrap())
            .arg(&domain)
            .arg(&problem)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            stdout.contains("Errors: 0,"),
            "VAL rejects {} with {}:\n{stdout}",
            problem.display(),
            domain.display()
        );
    }
}
