//! Every AST node's span covers exactly its text: names slice to their original spelling,
//! compound nodes to a balanced `( ... )`, numbers to the literal.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use tmpnav_pddl::*;

struct Walker<'a> {
    file: &'a SourceFile,
    nodes: usize,
}

impl Walker<'_> {
    fn name(&mut self, n: &Name) {
        assert_eq!(self.file.slice(n.span), n.original);
        assert_eq!(n.text, n.original.to_lowercase());
        self.nodes += 1;
    }

    fn list(&mut self, span: Span) {
        let text = self.file.slice(span);
        assert!(text.starts_with('(') && text.ends_with(')'), "{text:?}");
        let mut depth = 0i32;
        for c in text.chars() {
            depth += match c {
                '(' => 1,
                ')' => -1,
                _ => 0,
            };
        }
        assert_eq!(depth, 0, "{text:?}");
        self.nodes += 1;
    }

    fn typed(&mut self, items: &[TypedName]) {
        for t in items {
            self.name(&t.name);
            for n in t.ty.names() {
                self.name(n);
            }
        }
    }

    fn terms(&mut self, terms: &[Term]) {
        for t in terms {
            self.name(t.name());
        }
    }

    fn num(&mut self, n: &NumExpr) {
        match &n.kind {
            NumExprKind::Number(v) => {
                assert_eq!(self.file.slice(n.span).parse::<f64>().unwrap(), *v);
                self.nodes += 1;
            }
            NumExprKind::Duration => {
                assert_eq!(self.file.slice(n.span).to_lowercase(), "?duration")
            }
            NumExprKind::TotalTime => assert!(self.file.slice(n.span).contains("total-time")),
            NumExprKind::Fluent(f) => {
                self.list(f.span);
                assert_eq!(f.span, n.span);
                self.name(&f.function);
                self.terms(&f.args);
            }
            NumExprKind::Binary(_, a, b) => {
                self.list(n.span);
                self.num(a);
                self.num(b);
                assert!(n.span.start <= a.span.start && b.span.end <= n.span.end);
            }
            NumExprKind::Neg(a) => {
                self.list(n.span);
                self.num(a);
            }
        }
    }

    fn atom(&mut self, a: &Atom) {
        self.list(a.span);
        self.name(&a.predicate);
        self.terms(&a.args);
    }

    fn condition(&mut self, c: &Condition) {
        self.list(c.span);
        match &c.kind {
            ConditionKind::And(parts) | ConditionKind::Or(parts) => {
                parts.iter().for_each(|p| self.condition(p))
            }
            ConditionKind::Not(x) | ConditionKind::Timed(_, x) => self.condition(x),
            ConditionKind::Imply(a, b) => {
                self.condition(a);
                self.condition(b);
            }
            ConditionKind::Exists(vars, body) | ConditionKind::Forall(vars, body) => {
                self.typed(vars);
                self.condition(body);
            }
            ConditionKind::Atom(a) => {
                assert_eq!(a.span, c.span);
                self.atom(a);
            }
            ConditionKind::Equal(a, b) => self.terms(&[a.clone(), b.clone()]),
            ConditionKind::Compare(_, a, b) => {
                self.num(a);
                self.num(b);
            }
        }
    }

    fn effect(&mut self, e: &Effect) {
        self.list(e.span);
        match &e.kind {
            EffectKind::And(parts) => parts.iter().for_each(|p| self.effect(p)),
            EffectKind::Add(a) | EffectKind::Delete(a) => self.atom(a),
            EffectKind::Forall(vars, body) => {
                self.typed(vars);
                self.effect(body);
            }
            EffectKind::When(c, body) => {
                self.condition(c);
                self.effect(body);
            }
            EffectKind::Update(_, f, v) => {
                self.list(f.span);
                self.name(&f.function);
                self.terms(&f.args);
                self.num(v);
            }
            EffectKind::Timed(_, x) => self.effect(x),
        }
    }
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap()
}

#[test]
fn spans_cover_their_text_in_every_corpus_file() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let corpus = root.join("tests/corpus");
    let mut pairs = Vec::new();
    for family in [
        "blocks",
        "gripper",
        "logistics",
        "adl",
        "numeric",
        "temporal",
    ] {
        for p in ["p01.pddl", "p02.pddl"] {
            if corpus.join(family).join(p).exists() {
                pairs.push((
                    corpus.join(family).join("domain.pddl"),
                    corpus.join(family).join(p),
                ));
            }
        }
    }
    pairs.push((
        root.join("../../domains/office.pddl"),
        root.join("../../domains/office/c4.pddl"),
    ));
    let mut total = 0;
    for (d, p) in pairs {
        let domain = parse_domain(&read(&d), "d").unwrap();
        let mut w = Walker {
            file: &domain.source,
            nodes: 0,
        };
        w.list(domain.span);
        w.name(&domain.name);
        w.typed(&domain.types);
        w.typed(&domain.constants);
        for pred in &domain.predicates {
            w.list(pred.span);
            w.name(&pred.name);
            w.typed(&pred.parameters);
        }
        for f in &domain.functions {
            w.list(f.span);
            w.name(&f.name);
            w.typed(&f.parameters);
        }
        for a in &domain.actions {
            w.list(a.span);
            w.name(&a.name);
            w.typed(&a.parameters);
            if let ActionBody::Durative { duration, .. } = &a.body {
                for d in duration {
                    w.list(d.span);
                    w.num(&d.value);
                }
            }
            if let Some(c) = a.condition() {
                w.condition(c);
            }
            if let Some(e) = a.effect() {
                w.effect(e);
            }
        }
        total += w.nodes;
        let problem = parse_problem(&read(&p), "p").unwrap();
        let mut w = Walker {
            file: &problem.source,
            nodes: 0,
        };
        w.list(problem.span);
        w.name(&problem.name);
        w.name(&problem.domain_name);
        w.typed(&problem.objects);
        for i in &problem.init {
            w.list(i.span);
            match &i.kind {
                InitKind::Fact(a) | InitKind::Timed { atom: a, .. } => w.atom(a),
                InitKind::Value(f, _) => {
                    w.list(f.span);
                    w.name(&f.function);
                    w.terms(&f.args);
                }
            }
        }
        w.condition(&problem.goal);
        if let Some(m) = &problem.metric {
            w.list(m.span);
            w.num(&m.expr);
        }
        total += w.nodes;
    }
    assert!(total > 1000, "{total}");
}
