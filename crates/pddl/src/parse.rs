//! From S-expressions to the [`crate::ast`]: syntax only (names and scopes are checked in
//! [`crate::check`]). The parser reports as many errors as it can in one pass: a malformed
//! section or action is skipped, the rest is still read.

use crate::ast::*;
use crate::diagnostic::{Diagnostic, Diagnostics};
use crate::sexpr::{self, SExpr, SExprKind};
use crate::source::{SourceFile, Span};
use std::sync::Arc;

/// Parse a domain file. `file` is the name used in diagnostics.
pub fn parse_domain(source: &str, file: &str) -> Result<Domain, Diagnostics> {
    parse_domain_file(&SourceFile::new(file, source))
}

/// Parse a problem file. `file` is the name used in diagnostics.
pub fn parse_problem(source: &str, file: &str) -> Result<Problem, Diagnostics> {
    parse_problem_file(&SourceFile::new(file, source))
}

/// [`parse_domain`] on an already wrapped file.
pub fn parse_domain_file(file: &Arc<SourceFile>) -> Result<Domain, Diagnostics> {
    let top = sexpr::read(file)?;
    let mut p = Parser::new(file);
    let domain = p.domain(&top);
    p.finish(domain)
}

/// [`parse_problem`] on an already wrapped file.
pub fn parse_problem_file(file: &Arc<SourceFile>) -> Result<Problem, Diagnostics> {
    let top = sexpr::read(file)?;
    let mut p = Parser::new(file);
    let problem = p.problem(&top);
    p.finish(problem)
}

/// True if `text` is a PDDL number: optional `-`, digits, optional fraction.
pub(crate) fn parse_number(text: &str) -> Option<f64> {
    let digits = text.strip_prefix('-').unwrap_or(text);
    let (int, frac) = match digits.split_once('.') {
        Some((i, f)) => (i, Some(f)),
        None => (digits, None),
    };
    let all_digits = |s: &str| s.bytes().all(|b| b.is_ascii_digit());
    let ok = all_digits(int)
        && frac.is_none_or(all_digits)
        && (!int.is_empty() || frac.is_some_and(|f| !f.is_empty()));
    if !ok {
        return None;
    }
    text.parse::<f64>().ok().filter(|v| v.is_finite())
}

const DOMAIN_SECTIONS: &str = "`:requirements`, `:types`, `:constants`, `:predicates`, `:functions`, `:action` or `:durative-action`";
const PROBLEM_SECTIONS: &str =
    "`:domain`, `:requirements`, `:objects`, `:init`, `:goal` or `:metric`";
const TIME_SPEC_HINT: &str = "expected `at start`, `at end` or `over all`";

fn describe(e: &SExpr) -> String {
    match &e.kind {
        SExprKind::Atom(a) => format!("`{a}`"),
        SExprKind::List(items) if items.is_empty() => "`()`".to_owned(),
        SExprKind::List(items) => match items[0].atom() {
            Some(head) => format!("a list `({head} ...)`"),
            None => "a list".to_owned(),
        },
    }
}

struct Parser<'f> {
    file: &'f Arc<SourceFile>,
    diags: Diagnostics,
    /// The 0-ary functions of the domain's `:functions` (lower case), so that `(= f g)`
    /// with two bare names reads as a comparison when one of them is such a function.
    nullary_functions: Vec<String>,
}

impl<'f> Parser<'f> {
    fn new(file: &'f Arc<SourceFile>) -> Self {
        Parser {
            file,
            diags: Diagnostics::new(),
            nullary_functions: Vec::new(),
        }
    }

    fn finish<T>(self, value: Option<T>) -> Result<T, Diagnostics> {
        match value {
            Some(v) if !self.diags.has_errors() => Ok(v),
            _ => {
                let mut diags = self.diags;
                if !diags.has_errors() {
                    // Every path that returns None reports why; this only guards the rule.
                    diags.push(Diagnostic::error(
                        self.file,
                        Span::new(0, 0),
                        "the file could not be read",
                    ));
                }
                Err(diags)
            }
        }
    }

    fn error(&mut self, span: Span, message: impl Into<String>) {
        self.diags.push(Diagnostic::error(self.file, span, message));
    }

    fn push(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    fn diag(&self, span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic::error(self.file, span, message)
    }

    // ---- shared pieces -------------------------------------------------------------------

    /// The single `(define (KIND name) ...)` of the file: its name and its sections.
    fn define<'s>(
        &mut self,
        top: &'s [SExpr],
        kind: &str,
    ) -> Option<(&'s SExpr, Name, &'s [SExpr])> {
        let Some(first) = top.first() else {
            let end = self.file.text().len();
            self.error(
                Span::new(end, end),
                format!("the file is empty: expected `(define ({kind} NAME) ...)`"),
            );
            return None;
        };
        if let Some(extra) = top.get(1) {
            self.push(
                self.diag(
                    extra.span,
                    "unexpected text after the end of the `(define ...)`",
                )
                .with_label(self.file, first.span, "the definition ends here")
                .with_note("a file holds exactly one `(define ...)`"),
            );
        }
        let items = match first.list() {
            Some(items) if items.first().is_some_and(|h| h.is_word("define")) => items,
            _ => {
                self.error(
                    first.span,
                    format!(
                        "expected `(define ({kind} NAME) ...)`, found {}",
                        describe(first)
                    ),
                );
                return None;
            }
        };
        let Some(header) = items.get(1) else {
            self.error(
                first.span,
                format!("`(define` must be followed by `({kind} NAME)`"),
            );
            return None;
        };
        let name = match header.list() {
            Some([head, name]) if head.is_word(kind) => {
                self.name(name, &format!("a {kind} name"))?
            }
            Some([head, ..]) if head.is_word("domain") || head.is_word("problem") => {
                let other = head.atom().unwrap_or("").to_lowercase();
                self.error(
                    head.span,
                    format!("this is a {other} file, but a {kind} file was expected here: expected `({kind} NAME)`"),
                );
                return None;
            }
            _ => {
                self.error(
                    header.span,
                    format!("expected `({kind} NAME)`, found {}", describe(header)),
                );
                return None;
            }
        };
        Some((first, name, &items[2..]))
    }

    /// A section `(:key ...)`: its keyword (lower case, with the colon) and its elements.
    fn section<'s>(
        &mut self,
        e: &'s SExpr,
        kind: &str,
        expected: &str,
    ) -> Option<(String, &'s [SExpr])> {
        let keyword = e
            .list()
            .and_then(|items| items.first())
            .and_then(SExpr::atom)
            .filter(|a| a.starts_with(':'));
        match keyword {
            Some(k) => Some((k.to_lowercase(), &e.list().unwrap_or(&[])[1..])),
            None => {
                self.push(
                    self.diag(
                        e.span,
                        format!(
                            "expected a {kind} section such as `(:predicates ...)`, found {}",
                            describe(e)
                        ),
                    )
                    .with_note(format!("{kind} sections are {expected}")),
                );
                None
            }
        }
    }

    fn name(&mut self, e: &SExpr, what: &str) -> Option<Name> {
        let Some(text) = e.atom() else {
            self.error(e.span, format!("expected {what}, found {}", describe(e)));
            return None;
        };
        let first = text.chars().next().unwrap_or(' ');
        if first == '?' {
            self.error(
                e.span,
                format!("expected {what}, found the variable `{text}`"),
            );
            return None;
        }
        if !(first.is_alphabetic() || first == '_') {
            self.error(
                e.span,
                format!("expected {what}, found `{text}`: names start with a letter"),
            );
            return None;
        }
        Some(Name::new(text, e.span))
    }

    fn variable(&mut self, e: &SExpr, what: &str) -> Option<Name> {
        match e.atom() {
            Some(text) if text.starts_with('?') && text.len() > 1 => Some(Name::new(text, e.span)),
            Some(text) => {
                self.error(
                    e.span,
                    format!("expected {what}, found `{text}`: variables start with `?`"),
                );
                None
            }
            None => {
                self.error(e.span, format!("expected {what}, found {}", describe(e)));
                None
            }
        }
    }

    fn term(&mut self, e: &SExpr, owner: &Name, index: usize) -> Option<Term> {
        match e.atom() {
            Some(text) if text.starts_with('?') => {
                self.variable(e, "a variable").map(Term::Variable)
            }
            Some(_) => self
                .name(e, &format!("argument {} of `{owner}`", index + 1))
                .map(Term::Name),
            None => {
                self.error(
                    e.span,
                    format!(
                        "argument {} of `{owner}` is {}: arguments are object names or variables",
                        index + 1,
                        describe(e)
                    ),
                );
                None
            }
        }
    }

    fn type_ref(&mut self, e: &SExpr) -> Option<TypeRef> {
        match &e.kind {
            SExprKind::Atom(_) => self.name(e, "a type").map(TypeRef::Named),
            SExprKind::List(items) => {
                if !items.first().is_some_and(|h| h.is_word("either")) || items.len() < 2 {
                    self.error(
                        e.span,
                        format!(
                            "expected a type or `(either TYPE ...)`, found {}",
                            describe(e)
                        ),
                    );
                    return None;
                }
                let mut names = Vec::new();
                for item in &items[1..] {
                    names.push(self.name(item, "a type")?);
                }
                Some(TypeRef::Either(names, e.span))
            }
        }
    }

    /// `a b - t c - (either u v) d`; `variables` selects `?x` entries instead of names.
    fn typed_list(&mut self, items: &[SExpr], variables: bool, what: &str) -> Vec<TypedName> {
        let mut out: Vec<TypedName> = Vec::new();
        let mut pending: Vec<Name> = Vec::new();
        let mut i = 0;
        while i < items.len() {
            let item = &items[i];
            if item.is_word("-") {
                let Some(ty_expr) = items.get(i + 1) else {
                    self.error(
                        item.span,
                        "`-` at the end of the list must be followed by a type",
                    );
                    break;
                };
                if pending.is_empty() {
                    self.error(
                        item.span,
                        format!("`-` must follow the {what} it gives a type to"),
                    );
                }
                if let Some(ty) = self.type_ref(ty_expr) {
                    out.extend(pending.drain(..).map(|name| TypedName {
                        name,
                        ty: ty.clone(),
                    }));
                }
                pending.clear();
                i += 2;
                continue;
            }
            let name = if variables {
                self.variable(item, what)
            } else {
                self.name(item, what)
            };
            pending.extend(name);
            i += 1;
        }
        out.extend(pending.into_iter().map(|name| TypedName {
            name,
            ty: TypeRef::Implicit,
        }));
        out
    }

    fn variable_list(&mut self, e: &SExpr, what: &str) -> Option<Vec<TypedName>> {
        match e.list() {
            Some(items) => Some(self.typed_list(items, true, what)),
            None => {
                self.error(
                    e.span,
                    format!(
                        "expected a parenthesised list of {what} such as `(?x - type)`, found {}",
                        describe(e)
                    ),
                );
                None
            }
        }
    }

    fn requirements(&mut self, items: &[SExpr]) -> Vec<Requirement> {
        let mut out = Vec::new();
        for item in items {
            let Some(text) = item.atom() else {
                self.error(
                    item.span,
                    format!(
                        "expected a requirement such as `:strips`, found {}",
                        describe(item)
                    ),
                );
                continue;
            };
            match RequirementKind::from_keyword(text) {
                Some(kind) => out.push(Requirement {
                    kind,
                    span: item.span,
                }),
                None if RequirementKind::from_keyword(&format!(":{text}")).is_some() => self.error(
                    item.span,
                    format!("requirements start with a colon: write `:{text}`"),
                ),
                None => self.push(
                    self.diag(item.span, format!("`{text}` is not a PDDL requirement"))
                        .with_note("known requirements: :strips, :typing, :negative-preconditions, :disjunctive-preconditions, :equality, :existential-preconditions, :universal-preconditions, :quantified-preconditions, :conditional-effects, :adl, :fluents, :numeric-fluents, :durative-actions, :duration-inequalities, :timed-initial-literals, :action-costs"),
                ),
            }
        }
        out
    }

    // ---- domains ---------------------------------------------------------------------------

    fn domain(&mut self, top: &[SExpr]) -> Option<Domain> {
        let (define, name, sections) = self.define(top, "domain")?;
        let mut domain = Domain {
            name,
            requirements: Vec::new(),
            types: Vec::new(),
            constants: Vec::new(),
            predicates: Vec::new(),
            functions: Vec::new(),
            actions: Vec::new(),
            span: define.span,
            source: Arc::clone(self.file),
        };
        let mut seen: Vec<(String, Span)> = Vec::new();
        for section in sections {
            let Some((keyword, items)) = self.section(section, "domain", DOMAIN_SECTIONS) else {
                continue;
            };
            let once = matches!(
                keyword.as_str(),
                ":requirements" | ":types" | ":constants" | ":predicates" | ":functions"
            );
            if once {
                if let Some((_, first)) = seen.iter().find(|(k, _)| *k == keyword) {
                    self.push(
                        self.diag(
                            section.span,
                            format!("a second `{keyword}` section: a domain has at most one"),
                        )
                        .with_label(
                            self.file,
                            *first,
                            "the first one is here",
                        ),
                    );
                    continue;
                }
                seen.push((keyword.clone(), section.span));
            }
            match keyword.as_str() {
                ":requirements" => domain.requirements = self.requirements(items),
                ":types" => domain.types = self.typed_list(items, false, "type names"),
                ":constants" => domain.constants = self.typed_list(items, false, "constant names"),
                ":predicates" => domain.predicates = self.predicates(items),
                ":functions" => {
                    domain.functions = self.functions(items);
                    self.nullary_functions = domain
                        .functions
                        .iter()
                        .filter(|f| f.parameters.is_empty())
                        .map(|f| f.name.as_str().to_lowercase())
                        .collect();
                }
                ":action" | ":durative-action" => {
                    if let Some(action) = self.action(section, keyword == ":durative-action") {
                        domain.actions.push(action);
                    }
                }
                ":derived" => self.error(
                    section.span,
                    "not supported: derived predicates (`:derived`)",
                ),
                ":constraints" => self.error(
                    section.span,
                    "not supported: state-trajectory constraints (`:constraints`)",
                ),
                other => {
                    let head = section
                        .list()
                        .and_then(|l| l.first())
                        .map_or(section.span, |h| h.span);
                    let hint = match other {
                        ":objects" | ":init" | ":goal" | ":metric" | ":domain" => {
                            format!("`{other}` belongs in a problem file")
                        }
                        _ => format!("domain sections are {DOMAIN_SECTIONS}"),
                    };
                    self.push(
                        self.diag(head, format!("`{other}` is not a domain section"))
                            .with_note(hint),
                    );
                }
            }
        }
        Some(domain)
    }

    fn predicates(&mut self, items: &[SExpr]) -> Vec<PredicateDecl> {
        let mut out = Vec::new();
        for item in items {
            let Some([head, params @ ..]) = item.list() else {
                self.error(
                    item.span,
                    format!(
                        "expected a predicate declaration such as `(at ?x - place)`, found {}",
                        describe(item)
                    ),
                );
                continue;
            };
            let Some(name) = self.name(head, "a predicate name") else {
                continue;
            };
            let parameters = self.typed_list(params, true, "predicate parameters");
            out.push(PredicateDecl {
                name,
                parameters,
                span: item.span,
            });
        }
        out
    }

    fn functions(&mut self, items: &[SExpr]) -> Vec<FunctionDecl> {
        let mut out: Vec<FunctionDecl> = Vec::new();
        let mut untyped_from = 0;
        let mut i = 0;
        while i < items.len() {
            let item = &items[i];
            if item.is_word("-") {
                let Some(ty_expr) = items.get(i + 1) else {
                    self.error(
                        item.span,
                        "`-` at the end of `:functions` must be followed by a type (`number`)",
                    );
                    break;
                };
                if untyped_from == out.len() {
                    self.error(
                        item.span,
                        "`-` must follow the functions it gives a type to",
                    );
                }
                let ty = if ty_expr.is_word("number") {
                    Some(FunctionType::Number)
                } else {
                    self.type_ref(ty_expr).map(FunctionType::Object)
                };
                if let Some(ty) = ty {
                    for f in &mut out[untyped_from..] {
                        f.ty = ty.clone();
                    }
                }
                untyped_from = out.len();
                i += 2;
                continue;
            }
            i += 1;
            let Some([head, params @ ..]) = item.list() else {
                self.error(
                    item.span,
                    format!("expected a function declaration such as `(distance ?a ?b - place)`, found {}", describe(item)),
                );
                continue;
            };
            let Some(name) = self.name(head, "a function name") else {
                continue;
            };
            let parameters = self.typed_list(params, true, "function parameters");
            out.push(FunctionDecl {
                name,
                parameters,
                ty: FunctionType::Number,
                span: item.span,
            });
        }
        out
    }

    fn action(&mut self, e: &SExpr, durative: bool) -> Option<Action> {
        let items = e.list().unwrap_or(&[]);
        let kind = if durative {
            ":durative-action"
        } else {
            ":action"
        };
        let Some(name_expr) = items.get(1) else {
            self.error(
                e.span,
                format!("`({kind}` must be followed by the action's name"),
            );
            return None;
        };
        let name = self.name(name_expr, "an action name")?;
        let keys: &[&str] = if durative {
            &[":parameters", ":duration", ":condition", ":effect"]
        } else {
            &[":parameters", ":precondition", ":effect"]
        };
        let mut parameters = Vec::new();
        let mut duration = Vec::new();
        let mut condition = None;
        let mut effect = None;
        let mut seen: Vec<String> = Vec::new();
        let mut i = 2;
        while i < items.len() {
            let key_expr = &items[i];
            let Some(key) = key_expr
                .atom()
                .filter(|k| k.starts_with(':'))
                .map(str::to_lowercase)
            else {
                if key_expr.list().is_some_and(|l| {
                    l.first().and_then(SExpr::atom).is_some_and(|h| {
                        h.starts_with(':')
                            && h.len() > 1
                            && !keys.contains(&h.to_lowercase().as_str())
                    })
                }) {
                    let mut head = key_expr.head().unwrap_or_default();
                    if let Some(inner_name) =
                        key_expr.list().and_then(|l| l.get(1)).and_then(SExpr::atom)
                    {
                        head = format!("{head} {inner_name}");
                    }
                    self.push(
                        self.diag(
                            Span::new(e.span.start, e.span.start + 1),
                            format!("action `{name}` is not closed before `({head}` starts: a `)` is probably missing"),
                        )
                        .with_label(self.file, key_expr.span, "this section ends up inside the action"),
                    );
                } else {
                    self.push(
                        self.diag(
                            key_expr.span,
                            format!(
                                "expected a keyword such as `{}` in action `{name}`, found {}",
                                keys[0],
                                describe(key_expr)
                            ),
                        )
                        .with_note(format!("the parts of a `{kind}` are {}", keys.join(", "))),
                    );
                }
                i += 1;
                continue;
            };
            if !keys.contains(&key.as_str()) {
                let hint = match (key.as_str(), durative) {
                    (":precondition", true) => {
                        "durative actions use `:condition` (with `at start`, `at end`, `over all`)"
                            .to_owned()
                    }
                    (":condition", false) => "instantaneous actions use `:precondition`".to_owned(),
                    (":duration", false) => "only a `:durative-action` has a duration".to_owned(),
                    _ => format!("the parts of a `{kind}` are {}", keys.join(", ")),
                };
                self.push(
                    self.diag(
                        key_expr.span,
                        format!("`{key}` is not a part of a `{kind}`"),
                    )
                    .with_note(hint),
                );
                i += 2;
                continue;
            }
            let Some(value) = items.get(i + 1) else {
                self.error(
                    key_expr.span,
                    format!("`{key}` in action `{name}` has no value"),
                );
                break;
            };
            if seen.contains(&key) {
                self.error(
                    key_expr.span,
                    format!("`{key}` is given twice in action `{name}`"),
                );
                i += 2;
                continue;
            }
            seen.push(key.clone());
            match key.as_str() {
                ":parameters" => {
                    parameters = self.variable_list(value, "parameters").unwrap_or_default()
                }
                ":duration" => duration = self.duration(value),
                ":precondition" | ":condition" => condition = self.condition(value),
                _ => effect = self.effect(value),
            }
            i += 2;
        }
        let body = if durative {
            if !seen.iter().any(|k| k == ":duration") {
                self.error(
                    name.span,
                    format!("durative action `{name}` has no `:duration`"),
                );
            }
            ActionBody::Durative {
                duration,
                condition,
                effect,
            }
        } else {
            ActionBody::Instant {
                precondition: condition,
                effect,
            }
        };
        Some(Action {
            name,
            parameters,
            body,
            span: e.span,
        })
    }

    fn duration(&mut self, e: &SExpr) -> Vec<DurationConstraint> {
        let mut out = Vec::new();
        self.duration_into(e, None, &mut out);
        out
    }

    fn duration_into(
        &mut self,
        e: &SExpr,
        time: Option<TimeSpec>,
        out: &mut Vec<DurationConstraint>,
    ) {
        let Some(items) = e.list() else {
            self.error(
                e.span,
                format!(
                    "expected a duration constraint such as `(= ?duration 10)`, found {}",
                    describe(e)
                ),
            );
            return;
        };
        let head = e.head().unwrap_or_default();
        match head.as_str() {
            _ if items.is_empty() => {}
            "and" if time.is_none() => {
                for item in &items[1..] {
                    self.duration_into(item, None, out);
                }
            }
            "at" if time.is_none() && items.len() == 3 && items[2].list().is_some() => {
                let spec = if items[1].is_word("start") {
                    TimeSpec::AtStart
                } else if items[1].is_word("end") {
                    TimeSpec::AtEnd
                } else {
                    self.time_spec_error(&items[0], &items[1]);
                    return;
                };
                self.duration_into(&items[2], Some(spec), out);
            }
            "=" | "<=" | ">=" | "<" | ">" => {
                let op = compare_op(&head).unwrap_or(CompareOp::Eq);
                if items.len() != 3 {
                    self.error(
                        e.span,
                        format!(
                            "`{head}` in a duration takes two arguments: `({head} ?duration value)`"
                        ),
                    );
                    return;
                }
                if !items[1].is_word("?duration") {
                    self.error(
                        items[1].span,
                        format!("a duration constraint compares `?duration`, found {}: write `({head} ?duration value)`", describe(&items[1])),
                    );
                    return;
                }
                if let Some(value) = self.num_expr(&items[2], false) {
                    out.push(DurationConstraint {
                        op,
                        value,
                        time,
                        span: e.span,
                    });
                }
            }
            _ => self.error(
                e.span,
                format!(
                    "expected a duration constraint such as `(= ?duration 10)`, found {}",
                    describe(e)
                ),
            ),
        }
    }

    fn time_spec_error(&mut self, head: &SExpr, word: &SExpr) {
        let text = format!(
            "{} {}",
            head.atom().unwrap_or(""),
            word.atom()
                .map_or_else(|| "(...)".to_owned(), str::to_owned)
        );
        self.error(
            head.span.to(word.span),
            format!("`{text}` is not a time specifier: {TIME_SPEC_HINT}"),
        );
    }

    /// `(at start X)` / `(at end X)` / `(over all X)`: the time and X; reports
    /// `(at middle X)`-style mistakes. `None` when `items` is not a timed form at all.
    fn timed<'s>(&mut self, items: &'s [SExpr]) -> Option<Option<(TimeSpec, &'s SExpr)>> {
        let [head, word, body] = items else {
            return None;
        };
        body.list()?;
        if head.is_word("at") {
            if word.is_word("start") {
                return Some(Some((TimeSpec::AtStart, body)));
            }
            if word.is_word("end") {
                return Some(Some((TimeSpec::AtEnd, body)));
            }
        } else if head.is_word("over") {
            if word.is_word("all") {
                return Some(Some((TimeSpec::OverAll, body)));
            }
        } else {
            return None;
        }
        self.time_spec_error(head, word);
        Some(None)
    }

    // ---- conditions ------------------------------------------------------------------------

    fn condition(&mut self, e: &SExpr) -> Option<Condition> {
        let span = e.span;
        let Some(items) = e.list() else {
            self.error(
                span,
                format!(
                    "expected a condition in parentheses such as `(p ?x)`, found {}",
                    describe(e)
                ),
            );
            return None;
        };
        let Some(head_expr) = items.first() else {
            return Some(Condition {
                kind: ConditionKind::And(Vec::new()),
                span,
            });
        };
        let Some(head) = head_expr.atom().map(str::to_lowercase) else {
            self.error(
                head_expr.span,
                "a condition starts with a predicate name or a connective such as `and`, not with `(`",
            );
            return None;
        };
        let args = &items[1..];
        let kind = match head.as_str() {
            "and" | "or" => {
                let mut parts = Vec::new();
                let mut ok = true;
                for arg in args {
                    match self.condition(arg) {
                        Some(c) => parts.push(c),
                        None => ok = false,
                    }
                }
                if !ok {
                    return None;
                }
                if head == "and" {
                    ConditionKind::And(parts)
                } else {
                    ConditionKind::Or(parts)
                }
            }
            "not" => {
                let [inner] = args else {
                    self.error(
                        span,
                        format!("`not` takes exactly one condition, found {}", args.len()),
                    );
                    return None;
                };
                ConditionKind::Not(Box::new(self.condition(inner)?))
            }
            "imply" => {
                let [a, b] = args else {
                    self.error(
                        span,
                        format!("`imply` takes exactly two conditions, found {}", args.len()),
                    );
                    return None;
                };
                let a = self.condition(a);
                let b = self.condition(b);
                ConditionKind::Imply(Box::new(a?), Box::new(b?))
            }
            "exists" | "forall" => {
                let [vars, body] = args else {
                    self.error(span, format!("`{head}` takes a variable list and a condition: `({head} (?x - type) condition)`"));
                    return None;
                };
                let vars = self.variable_list(vars, "quantified variables");
                let body = self.condition(body);
                let (vars, body) = (vars?, Box::new(body?));
                if head == "exists" {
                    ConditionKind::Exists(vars, body)
                } else {
                    ConditionKind::Forall(vars, body)
                }
            }
            "at" | "over" => match self.timed(items) {
                Some(Some((time, body))) => {
                    ConditionKind::Timed(time, Box::new(self.condition(body)?))
                }
                Some(None) => return None,
                None => ConditionKind::Atom(self.atom(items, span)?),
            },
            "=" | "<" | "<=" | ">" | ">=" => {
                let [a, b] = args else {
                    self.error(
                        span,
                        format!("`{head}` compares exactly two values, found {}", args.len()),
                    );
                    return None;
                };
                let is_term = |x: &SExpr| {
                    x.atom().is_some_and(|t| {
                        parse_number(t).is_none() && !t.eq_ignore_ascii_case("?duration")
                    })
                };
                // A bare name may also be a 0-ary function (PDDL 2.1's f-head): `(= f 3)`
                // compares numbers, and so does `(= f g)` when one of them is such a function.
                let is_nullary_function = |x: &SExpr| {
                    x.atom().is_some_and(|t| {
                        self.nullary_functions
                            .iter()
                            .any(|f| f.eq_ignore_ascii_case(t))
                    })
                };
                if head == "="
                    && is_term(a)
                    && is_term(b)
                    && !(is_nullary_function(a) || is_nullary_function(b))
                {
                    let owner = Name::new("=", head_expr.span);
                    ConditionKind::Equal(self.term(a, &owner, 0)?, self.term(b, &owner, 1)?)
                } else {
                    let op = compare_op(&head).unwrap_or(CompareOp::Eq);
                    let a = self.num_expr(a, false);
                    let b = self.num_expr(b, false);
                    ConditionKind::Compare(op, a?, b?)
                }
            }
            "when" | "increase" | "decrease" | "assign" | "scale-up" | "scale-down" => {
                self.error(
                    head_expr.span,
                    format!("`{head}` is an effect and cannot be used in a condition"),
                );
                return None;
            }
            "preference" => {
                self.error(head_expr.span, "not supported: preferences");
                return None;
            }
            _ => ConditionKind::Atom(self.atom(items, span)?),
        };
        Some(Condition { kind, span })
    }

    fn atom(&mut self, items: &[SExpr], span: Span) -> Option<Atom> {
        let predicate = self.name(&items[0], "a predicate name")?;
        let mut args = Vec::new();
        let mut ok = true;
        for (index, arg) in items[1..].iter().enumerate() {
            match self.term(arg, &predicate, index) {
                Some(t) => args.push(t),
                None => ok = false,
            }
        }
        ok.then_some(Atom {
            predicate,
            args,
            span,
        })
    }

    // ---- effects ---------------------------------------------------------------------------

    fn effect(&mut self, e: &SExpr) -> Option<Effect> {
        let span = e.span;
        let Some(items) = e.list() else {
            self.error(
                span,
                format!(
                    "expected an effect in parentheses such as `(p ?x)`, found {}",
                    describe(e)
                ),
            );
            return None;
        };
        let Some(head_expr) = items.first() else {
            return Some(Effect {
                kind: EffectKind::And(Vec::new()),
                span,
            });
        };
        let Some(head) = head_expr.atom().map(str::to_lowercase) else {
            self.error(
                head_expr.span,
                "an effect starts with a predicate name or a keyword such as `and`, not with `(`",
            );
            return None;
        };
        let args = &items[1..];
        let kind = match head.as_str() {
            "and" => {
                let mut parts = Vec::new();
                let mut ok = true;
                for arg in args {
                    match self.effect(arg) {
                        Some(x) => parts.push(x),
                        None => ok = false,
                    }
                }
                if !ok {
                    return None;
                }
                EffectKind::And(parts)
            }
            "not" => {
                let [inner] = args else {
                    self.error(
                        span,
                        format!("`not` takes exactly one fact, found {}", args.len()),
                    );
                    return None;
                };
                match inner.list() {
                    Some(inner_items)
                        if !inner_items.is_empty()
                            && inner_items[0].atom().is_some_and(|h| !is_keyword_head(h)) =>
                    {
                        EffectKind::Delete(self.atom(inner_items, inner.span)?)
                    }
                    _ => {
                        self.error(
                            inner.span,
                            format!(
                                "`not` in an effect deletes one fact `(p ...)`, found {}",
                                describe(inner)
                            ),
                        );
                        return None;
                    }
                }
            }
            "forall" => {
                let [vars, body] = args else {
                    self.error(span, "`forall` takes a variable list and an effect: `(forall (?x - type) effect)`");
                    return None;
                };
                let vars = self.variable_list(vars, "quantified variables");
                let body = self.effect(body);
                EffectKind::Forall(vars?, Box::new(body?))
            }
            "when" => {
                let [cond, body] = args else {
                    self.error(
                        span,
                        "`when` takes a condition and an effect: `(when condition effect)`",
                    );
                    return None;
                };
                let cond = self.condition(cond);
                let body = self.effect(body);
                EffectKind::When(cond?, Box::new(body?))
            }
            "assign" | "increase" | "decrease" | "scale-up" | "scale-down" => {
                let op = match head.as_str() {
                    "assign" => AssignOp::Assign,
                    "increase" => AssignOp::Increase,
                    "decrease" => AssignOp::Decrease,
                    "scale-up" => AssignOp::ScaleUp,
                    _ => AssignOp::ScaleDown,
                };
                let [target, value] = args else {
                    self.error(span, format!("`{head}` takes a function and a value: `({head} (f ...) value)`, found {} arguments", args.len()));
                    return None;
                };
                let Some(target) = self.fluent_head(target, true) else {
                    self.error(
                        target.span,
                        format!(
                            "`{head}` updates a function: write `({head} (f ...) value)` or, for a function without arguments, `({head} f value)`; found {}",
                            describe(target)
                        ),
                    );
                    return None;
                };
                let value = self.num_expr(value, false);
                EffectKind::Update(op, target?, value?)
            }
            "at" | "over" => match self.timed(items) {
                Some(Some((TimeSpec::OverAll, _))) => {
                    self.error(
                        head_expr.span.to(items[1].span),
                        "`over all` cannot be used in an effect: effects happen `at start` or `at end`",
                    );
                    return None;
                }
                Some(Some((time, body))) => EffectKind::Timed(time, Box::new(self.effect(body)?)),
                Some(None) => return None,
                None => EffectKind::Add(self.atom(items, span)?),
            },
            "or" | "imply" | "exists" | "=" | "<" | "<=" | ">" | ">=" => {
                self.error(
                    head_expr.span,
                    format!("`{head}` is a condition and cannot be used as an effect"),
                );
                return None;
            }
            _ => EffectKind::Add(self.atom(items, span)?),
        };
        Some(Effect { kind, span })
    }

    // ---- numbers ---------------------------------------------------------------------------

    /// An f-head (PDDL 2.1): `(f args...)`, or a bare function symbol `f` for a 0-ary
    /// function. `None` when `e` has neither shape (no diagnostic, so the caller says what
    /// it expected); `Some(None)` when it is an f-head whose arguments were reported.
    fn fluent_head(&mut self, e: &SExpr, allow_variables: bool) -> Option<Option<FluentRef>> {
        match &e.kind {
            SExprKind::List(items)
                if items
                    .first()
                    .and_then(SExpr::atom)
                    .is_some_and(|h| !is_keyword_head(h)) =>
            {
                Some(self.fluent_ref(items, e.span, allow_variables))
            }
            SExprKind::Atom(text) if is_function_symbol(text) => Some(Some(FluentRef {
                function: Name::new(text, e.span),
                args: Vec::new(),
                span: e.span,
            })),
            _ => None,
        }
    }

    fn fluent_ref(
        &mut self,
        items: &[SExpr],
        span: Span,
        allow_variables: bool,
    ) -> Option<FluentRef> {
        let function = self.name(&items[0], "a function name")?;
        let mut args = Vec::new();
        let mut ok = true;
        for (index, arg) in items[1..].iter().enumerate() {
            match self.term(arg, &function, index) {
                Some(Term::Variable(v)) if !allow_variables => {
                    self.error(
                        v.span,
                        format!("`{v}` is a variable: initial values name objects"),
                    );
                    ok = false;
                }
                Some(t) => args.push(t),
                None => ok = false,
            }
        }
        ok.then_some(FluentRef {
            function,
            args,
            span,
        })
    }

    fn num_expr(&mut self, e: &SExpr, allow_total_time: bool) -> Option<NumExpr> {
        let span = e.span;
        let kind = match &e.kind {
            SExprKind::Atom(text) => {
                if let Some(v) = parse_number(text) {
                    NumExprKind::Number(v)
                } else if text.eq_ignore_ascii_case("?duration") {
                    NumExprKind::Duration
                } else if text.eq_ignore_ascii_case("total-time") && allow_total_time {
                    NumExprKind::TotalTime
                } else if text == "#t" {
                    self.error(span, "not supported: continuous effects (`#t`)");
                    return None;
                } else if text.starts_with('?') {
                    self.error(
                        span,
                        format!("`{text}` is an object variable, not a number: only `?duration` and functions `(f ...)` have numeric values"),
                    );
                    return None;
                } else if !is_function_symbol(text) {
                    self.error(
                        span,
                        format!("`{text}` is not a number: PDDL numbers are written like `10`, `-2` or `0.5`"),
                    );
                    return None;
                } else {
                    // A bare f-head: the 0-ary function `text` (checked like `(text)`).
                    NumExprKind::Fluent(FluentRef {
                        function: Name::new(text, span),
                        args: Vec::new(),
                        span,
                    })
                }
            }
            SExprKind::List(items) => {
                let Some(head_expr) = items.first() else {
                    self.error(span, "expected a numeric expression, found `()`");
                    return None;
                };
                let head = head_expr.atom().map(str::to_lowercase).unwrap_or_default();
                let args = &items[1..];
                match head.as_str() {
                    "+" | "-" | "*" | "/" => {
                        let op = match head.as_str() {
                            "+" => BinaryOp::Add,
                            "-" => BinaryOp::Sub,
                            "*" => BinaryOp::Mul,
                            _ => BinaryOp::Div,
                        };
                        let n_ary = matches!(op, BinaryOp::Add | BinaryOp::Mul);
                        let ok_count = match op {
                            BinaryOp::Sub => args.len() == 1 || args.len() == 2,
                            BinaryOp::Div => args.len() == 2,
                            _ => args.len() >= 2,
                        };
                        if !ok_count {
                            let expected = if n_ary {
                                "two or more"
                            } else if head == "-" {
                                "one or two"
                            } else {
                                "two"
                            };
                            self.error(
                                span,
                                format!(
                                    "`{head}` takes {expected} arguments, found {}",
                                    args.len()
                                ),
                            );
                            return None;
                        }
                        let mut operands = Vec::new();
                        for arg in args {
                            operands.push(self.num_expr(arg, allow_total_time));
                        }
                        let operands: Option<Vec<NumExpr>> = operands.into_iter().collect();
                        let mut operands = operands?.into_iter();
                        let first = operands.next()?;
                        if op == BinaryOp::Sub && args.len() == 1 {
                            NumExprKind::Neg(Box::new(first))
                        } else {
                            let mut acc = first;
                            for next in operands {
                                let s = acc.span.to(next.span);
                                acc = NumExpr {
                                    kind: NumExprKind::Binary(op, Box::new(acc), Box::new(next)),
                                    span: s,
                                };
                            }
                            // The folded node takes the span of the whole `( ... )`.
                            return Some(NumExpr {
                                kind: acc.kind,
                                span,
                            });
                        }
                    }
                    "total-time" if allow_total_time && args.is_empty() => NumExprKind::TotalTime,
                    _ if head_expr.atom().is_some() && !is_keyword_head(&head) => {
                        NumExprKind::Fluent(self.fluent_ref(items, span, true)?)
                    }
                    _ => {
                        self.error(
                            span,
                            format!("expected a numeric expression such as `(f ?x)`, `10` or `(+ a b)`, found {}", describe(e)),
                        );
                        return None;
                    }
                }
            }
        };
        Some(NumExpr { kind, span })
    }

    // ---- problems --------------------------------------------------------------------------

    fn problem(&mut self, top: &[SExpr]) -> Option<Problem> {
        let (define, name, sections) = self.define(top, "problem")?;
        let mut domain_name = None;
        let mut requirements = Vec::new();
        let mut objects = Vec::new();
        let mut init = Vec::new();
        let mut goal = None;
        let mut metric = None;
        let mut seen: Vec<(String, Span)> = Vec::new();
        for section in sections {
            let Some((keyword, items)) = self.section(section, "problem", PROBLEM_SECTIONS) else {
                continue;
            };
            if let Some((_, first)) = seen.iter().find(|(k, _)| *k == keyword) {
                self.push(
                    self.diag(
                        section.span,
                        format!("a second `{keyword}` section: a problem has at most one"),
                    )
                    .with_label(self.file, *first, "the first one is here"),
                );
                continue;
            }
            seen.push((keyword.clone(), section.span));
            match keyword.as_str() {
                ":domain" => match items {
                    [n] => domain_name = self.name(n, "a domain name"),
                    _ => self.error(section.span, "expected `(:domain NAME)`"),
                },
                ":requirements" => requirements = self.requirements(items),
                ":objects" => objects = self.typed_list(items, false, "object names"),
                ":init" => init = self.init(items),
                ":goal" => match items {
                    [g] => goal = self.condition(g),
                    _ => self.error(section.span, format!("`(:goal ...)` holds exactly one condition (use `and` for several), found {}", items.len())),
                },
                ":metric" => metric = self.metric(section, items),
                ":length" => {}
                ":constraints" => self.error(section.span, "not supported: state-trajectory constraints (`:constraints`)"),
                other => {
                    let head = section.list().and_then(|l| l.first()).map_or(section.span, |h| h.span);
                    let hint = match other {
                        ":action" | ":durative-action" | ":predicates" | ":types" | ":functions" | ":constants" => {
                            format!("`{other}` belongs in a domain file")
                        }
                        _ => format!("problem sections are {PROBLEM_SECTIONS}"),
                    };
                    self.push(
                        self.diag(head, format!("`{other}` is not a problem section"))
                            .with_note(hint),
                    );
                }
            }
        }
        let open = Span::new(define.span.start, define.span.start + 1);
        if !seen.iter().any(|(k, _)| k == ":domain") {
            self.error(
                open,
                "the problem does not name its domain: add `(:domain NAME)`",
            );
        }
        if !seen.iter().any(|(k, _)| k == ":goal") {
            self.error(open, "the problem has no `(:goal ...)`");
        }
        Some(Problem {
            name,
            domain_name: domain_name?,
            requirements,
            objects,
            init,
            goal: goal?,
            metric,
            span: define.span,
            source: Arc::clone(self.file),
        })
    }

    fn init(&mut self, items: &[SExpr]) -> Vec<InitElement> {
        let mut out = Vec::new();
        for item in items {
            if let Some(kind) = self.init_element(item) {
                out.push(InitElement {
                    kind,
                    span: item.span,
                });
            }
        }
        out
    }

    fn init_element(&mut self, item: &SExpr) -> Option<InitKind> {
        let Some(items) = item.list().filter(|l| !l.is_empty()) else {
            self.error(
                item.span,
                format!(
                    "expected an initial fact `(p a b)` or value `(= (f a) 3)`, found {}",
                    describe(item)
                ),
            );
            return None;
        };
        let head = item.head().unwrap_or_default();
        match head.as_str() {
            "=" => {
                let [_, target, value] = items else {
                    self.error(
                        item.span,
                        "an initial value is written `(= (f objects) number)`",
                    );
                    return None;
                };
                let Some(fluent) = self.fluent_head(target, false) else {
                    self.error(
                        target.span,
                        format!(
                            "expected a function `(f objects)` or a 0-ary function `f`, found {}",
                            describe(target)
                        ),
                    );
                    return None;
                };
                let Some(number) = value.atom().and_then(parse_number) else {
                    self.error(
                        value.span,
                        format!(
                            "an initial value must be a number, found {}",
                            describe(value)
                        ),
                    );
                    return None;
                };
                Some(InitKind::Value(fluent?, number))
            }
            "at" if items.len() == 3 && items[2].list().is_some() => {
                let Some(time) = items[1].atom().and_then(parse_number) else {
                    self.error(
                        items[1].span,
                        format!("a timed initial literal is written `(at TIME (p ...))`; {} is not a number", describe(&items[1])),
                    );
                    return None;
                };
                if time < 0.0 {
                    self.error(
                        items[1].span,
                        "a timed initial literal cannot happen before time 0",
                    );
                    return None;
                }
                let literal = &items[2];
                let lit_items = literal.list().unwrap_or(&[]);
                let (atom_items, atom_span, positive) = match literal.head().as_deref() {
                    Some("not") => match lit_items {
                        [_, inner] if inner.list().is_some_and(|l| !l.is_empty()) => {
                            (inner.list().unwrap_or(&[]), inner.span, false)
                        }
                        _ => {
                            self.error(literal.span, "expected `(not (p objects))`");
                            return None;
                        }
                    },
                    Some("=") => {
                        self.error(
                            literal.span,
                            "not supported: timed initial fluents (`(at t (= (f) v))`)",
                        );
                        return None;
                    }
                    Some(_) => (lit_items, literal.span, true),
                    None => {
                        self.error(
                            literal.span,
                            format!("expected a fact `(p objects)`, found {}", describe(literal)),
                        );
                        return None;
                    }
                };
                let atom = self.ground_atom(atom_items, atom_span)?;
                Some(InitKind::Timed {
                    time,
                    atom,
                    positive,
                })
            }
            "not" => {
                self.error(
                    item.span,
                    "`:init` lists only true facts: leave out `(not ...)`, everything not listed is false",
                );
                None
            }
            _ => Some(InitKind::Fact(self.ground_atom(items, item.span)?)),
        }
    }

    fn ground_atom(&mut self, items: &[SExpr], span: Span) -> Option<Atom> {
        let atom = self.atom(items, span)?;
        if let Some(v) = atom.args.iter().find(|t| matches!(t, Term::Variable(_))) {
            self.error(
                v.span(),
                format!("`{}` is a variable: initial facts name objects", v.name()),
            );
            return None;
        }
        Some(atom)
    }

    fn metric(&mut self, section: &SExpr, items: &[SExpr]) -> Option<Metric> {
        let [direction, expr] = items else {
            self.error(
                section.span,
                "expected `(:metric minimize EXPRESSION)` or `(:metric maximize EXPRESSION)`",
            );
            return None;
        };
        let optimization = if direction.is_word("minimize") {
            Optimization::Minimize
        } else if direction.is_word("maximize") {
            Optimization::Maximize
        } else {
            self.error(
                direction.span,
                format!(
                    "{} is not a metric direction: expected `minimize` or `maximize`",
                    describe(direction)
                ),
            );
            return None;
        };
        let expr = self.num_expr(expr, true)?;
        Some(Metric {
            optimization,
            expr,
            span: section.span,
        })
    }
}

fn compare_op(head: &str) -> Option<CompareOp> {
    Some(match head {
        "<" => CompareOp::Lt,
        "<=" => CompareOp::Le,
        "=" => CompareOp::Eq,
        ">=" => CompareOp::Ge,
        ">" => CompareOp::Gt,
        _ => return None,
    })
}

/// Whether a bare word can name a function: not a number, variable, keyword or `#t`.
fn is_function_symbol(text: &str) -> bool {
    !text.starts_with(|c: char| c.is_ascii_digit() || matches!(c, '-' | '.' | '+' | '?' | '#'))
        && !is_keyword_head(text)
}

/// Heads that are PDDL keywords, never predicate or function names.
fn is_keyword_head(head: &str) -> bool {
    matches!(
        head.to_lowercase().as_str(),
        "and"
            | "or"
            | "not"
            | "imply"
            | "exists"
            | "forall"
            | "when"
            | "="
            | "<"
            | "<="
            | ">"
            | ">="
            | "+"
            | "-"
            | "*"
            | "/"
            | "assign"
            | "increase"
            | "decrease"
            | "scale-up"
            | "scale-down"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers() {
        assert_eq!(parse_number("10"), Some(10.0));
        assert_eq!(parse_number("-2.5"), Some(-2.5));
        assert_eq!(parse_number(".5"), Some(0.5));
        assert_eq!(parse_number("1."), Some(1.0));
        for bad in ["", "-", ".", "1e5", "inf", "nan", "1.2.3", "+1", "x1"] {
            assert_eq!(parse_number(bad), None, "{bad}");
        }
    }
}
