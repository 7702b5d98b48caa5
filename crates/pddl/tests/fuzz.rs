//! Bounded fuzzing inside `cargo test`: random byte strings and random token mutations of
//! the corpus never make the reader panic, and every diagnostic points inside its file.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use proptest::prelude::*;
use std::path::Path;
use tmpnav_pddl::*;

fn corpus_texts() -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus");
    let mut out = Vec::new();
    let mut dirs = vec![root];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "pddl") {
                out.push((
                    path.display().to_string(),
                    std::fs::read_to_string(&path).unwrap(),
                ));
            }
        }
    }
    out.sort();
    out
}

/// Split into tokens that keep the text intact when joined: parens, runs of whitespace,
/// comments, atoms.
fn tokens(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut current = String::new();
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '(' | ')' => {
                if !current.is_empty() {
                    out.push(std::mem::take(&mut current));
                }
                out.push(c.to_string());
            }
            c if c.is_whitespace() => {
                if !current.is_empty() {
                    out.push(std::mem::take(&mut current));
                }
                let mut ws = c.to_string();
                while let Some(&n) = chars.peek() {
                    if !n.is_whitespace() {
                        break;
                    }
                    ws.push(n);
                    chars.next();
                }
                out.push(ws);
            }
            c => current.push(c),
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    out
}

const POOL: &[&str] = &[
    "(",
    ")",
    " ",
    "-",
    "?x",
    "?duration",
    "and",
    "or",
    "not",
    "at",
    "start",
    "end",
    "over",
    "all",
    "forall",
    "exists",
    "when",
    "imply",
    "=",
    "<=",
    ">",
    "+",
    "-1.5",
    "0",
    "10",
    "either",
    "object",
    ":action",
    ":durative-action",
    ":parameters",
    ":effect",
    ":precondition",
    ":condition",
    ":duration",
    ":types",
    ":predicates",
    ":functions",
    ":requirements",
    ":typing",
    ":objects",
    ":init",
    ":goal",
    ":metric",
    "minimize",
    "total-time",
    "increase",
    "assign",
    "scale-up",
    "define",
    "domain",
    "problem",
    ";",
    "\n",
    "é",
    "\t",
    "#t",
    "number",
];

/// Every diagnostic's positions lie inside its file, and rendering works.
fn assert_valid(diags: &Diagnostics) {
    for d in diags {
        let text = d.file.text();
        assert!(
            d.span.start <= d.span.end && d.span.end <= text.len(),
            "{d}: span {:?} outside {} bytes",
            d.span,
            text.len()
        );
        let pos = d.position();
        let lines = text.split('\n').count();
        assert!(
            pos.line >= 1 && pos.line <= lines,
            "{d}: line {} of {lines}",
            pos.line
        );
        assert!(pos.column >= 1);
        assert!(!d.message.is_empty());
        for label in &d.labels {
            assert!(label.span.end <= label.file.text().len());
        }
    }
    let rendered = diags.render();
    if !diags.is_empty() {
        assert!(!rendered.is_empty());
    }
}

/// Run everything the crate offers on one text.
fn exercise(text: &str, domains: &[Domain]) {
    match parse_domain(text, "fuzz.pddl") {
        Ok(domain) => assert_valid(&check_domain(&domain)),
        Err(d) => {
            assert!(d.has_errors());
            assert_valid(&d);
        }
    }
    match parse_problem(text, "fuzz.pddl") {
        Ok(problem) => {
            for domain in domains {
                assert_valid(&check_problem(domain, &problem));
            }
        }
        Err(d) => {
            assert!(d.has_errors());
            assert_valid(&d);
        }
    }
    match parse_plan(text, "fuzz.plan") {
        Ok(plan) => {
            // Whatever was read writes back to something that reads the same.
            let again = match plan.format {
                PlanFormat::Temporal => plan.to_temporal(),
                PlanFormat::Sequential => plan.to_sequential(),
            };
            let reread = parse_plan(&again, "again.plan").unwrap();
            assert_eq!(reread.steps.len(), plan.steps.len());
        }
        Err(d) => assert_valid(&d),
    }
}

fn corpus_domains(texts: &[(String, String)]) -> Vec<Domain> {
    texts
        .iter()
        .filter_map(|(name, text)| parse_domain(text, name).ok())
        .collect()
}

#[derive(Debug, Clone)]
enum Mutation {
    Delete(usize),
    Insert(usize, usize),
    Swap(usize, usize),
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::Delete),
        (any::<usize>(), 0..POOL.len()).prop_map(|(i, j)| Mutation::Insert(i, j)),
        (any::<usize>(), any::<usize>()).prop_map(|(i, j)| Mutation::Swap(i, j)),
        any::<usize>().prop_map(Mutation::Truncate),
    ]
}

fn mutate(text: &str, mutations: &[Mutation]) -> String {
    let mut toks = tokens(text);
    for m in mutations {
        if toks.is_empty() {
            break;
        }
        let n = toks.len();
        match *m {
            Mutation::Delete(i) => {
                toks.remove(i % n);
            }
            Mutation::Insert(i, j) => toks.insert(i % (n + 1), POOL[j].to_owned()),
            Mutation::Swap(i, j) => toks.swap(i % n, j % n),
            Mutation::Truncate(i) => toks.truncate(i % n),
        }
    }
    toks.concat()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        exercise(&text, &[]);
    }

    #[test]
    fn random_pddl_tokens_never_panic(picks in proptest::collection::vec(0..POOL.len(), 0..120)) {
        let text: String = picks.iter().map(|&i| POOL[i]).collect::<Vec<_>>().join(" ");
        exercise(&text, &[]);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn corpus_mutations_never_panic(file in any::<usize>(), mutations in proptest::collection::vec(mutation(), 1..6)) {
        thread_local! {
            static CORPUS: (Vec<(String, String)>, Vec<Domain>) = {
                let texts = corpus_texts();
                let domains = corpus_domains(&texts);
                (texts, domains)
            };
        }
        CORPUS.with(|(texts, domains)| {
            let (_, text) = &texts[file % texts.len()];
            let mutated = mutate(text, &mutations);
            exercise(&mutated, domains);
        });
    }
}

#[test]
fn tokens_rejoin_to_the_text() {
    for (name, text) in corpus_texts() {
        assert_eq!(tokens(&text).concat(), text, "{name}");
    }
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let text = "(".repeat(100_000);
    let err = parse_domain(&text, "deep.pddl").unwrap_err();
    assert_eq!(
        err.records()[0].message,
        "parentheses are nested more than 200 deep"
    );
    let text = format!(
        "(define (domain d) (:predicates (p)) (:action a :effect {}(p){}))",
        "(and ".repeat(150),
        ")".repeat(150)
    );
    let domain = parse_domain(&text, "deep.pddl").unwrap();
    assert!(check_domain(&domain).is_empty());
}
