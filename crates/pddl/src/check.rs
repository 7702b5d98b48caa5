//! Checks after parsing: every name is declared (types, predicates, functions, constants,
//! objects, variables), every use has the declared arity and compatible types, nothing is
//! declared twice, time specifiers and `?duration` appear only where PDDL 2.1 allows them,
//! and every requirement the file relies on is declared (a warning when it is not).

use crate::ast::*;
use crate::diagnostic::{Diagnostic, Diagnostics};
use crate::source::{SourceFile, Span};
use std::collections::HashMap;
use std::sync::Arc;

/// Check a parsed domain on its own. Errors make the domain unusable; warnings do not.
pub fn check_domain(domain: &Domain) -> Diagnostics {
    let mut c = Checker::new(domain, &domain.source, None);
    c.declarations();
    for action in &domain.actions {
        c.action(action);
    }
    c.requirement_warnings(&domain.requirements, "domain");
    c.diags
}

/// Check a parsed problem against its domain (which should have passed
/// [`check_domain`]; its own diagnostics are not repeated here).
pub fn check_problem(domain: &Domain, problem: &Problem) -> Diagnostics {
    let mut c = Checker::new(domain, &problem.source, Some(problem));
    c.problem(problem);
    let mut requirements = domain.requirements.clone();
    requirements.extend(problem.requirements.iter().cloned());
    c.requirement_warnings(&requirements, "problem");
    c.diags
}

/// Where a condition or effect sits, for the rules on time specifiers and `?duration`.
#[derive(Clone, Copy)]
struct Context<'a> {
    /// The action being checked (`None` in a problem).
    action: Option<&'a Name>,
    /// Inside a `:durative-action`.
    durative: bool,
    /// Already under `at start` / `at end` / `over all`.
    timed: bool,
    /// Under a connective that a time specifier may not appear below (`or`, `not`, ...).
    below_connective: bool,
    /// Checking a goal (problem).
    goal: bool,
    /// Checking `:init` (problem).
    init: bool,
}

struct Checker<'a> {
    domain: &'a Domain,
    file: &'a Arc<SourceFile>,
    diags: Diagnostics,
    types: HashMap<&'a str, &'a TypedName>,
    predicates: HashMap<&'a str, &'a PredicateDecl>,
    functions: HashMap<&'a str, &'a FunctionDecl>,
    /// Constants of the domain and, when checking a problem, its objects.
    objects: HashMap<&'a str, (&'a TypedName, bool)>,
    /// First use of each requirement: where and what used it.
    used: Vec<(RequirementKind, Arc<SourceFile>, Span, String)>,
    /// Each declared type with all its ancestors (itself and `object` included), so that
    /// argument checks on large problems do not walk the hierarchy again and again.
    ancestors: HashMap<&'a str, Vec<&'a str>>,
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

fn suggestion<'n>(name: &str, candidates: impl Iterator<Item = &'n str>) -> Option<String> {
    candidates
        .map(|c| (edit_distance(name, c), c))
        .filter(|(d, c)| *d <= 2 && *d < name.len().max(c.len()))
        .min()
        .map(|(_, c)| format!("did you mean `{c}`?"))
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

impl<'a> Checker<'a> {
    fn new(domain: &'a Domain, file: &'a Arc<SourceFile>, problem: Option<&'a Problem>) -> Self {
        let mut c = Checker {
            domain,
            file,
            diags: Diagnostics::new(),
            types: HashMap::new(),
            predicates: HashMap::new(),
            functions: HashMap::new(),
            objects: HashMap::new(),
            used: Vec::new(),
            ancestors: HashMap::new(),
        };
        for t in domain
            .types
            .iter()
            .map(|t| t.name.as_str())
            .chain(["object"])
        {
            let mut all: Vec<&'a str> = vec![t];
            let mut i = 0;
            while i < all.len() {
                for parent in domain.parents_of(all[i]) {
                    if !all.contains(&parent) {
                        all.push(parent);
                    }
                }
                i += 1;
            }
            if !all.contains(&"object") {
                all.push("object");
            }
            c.ancestors.insert(t, all);
        }
        // Tables keep the first declaration; duplicates are reported by `declarations`.
        for t in &domain.types {
            c.types.entry(t.name.as_str()).or_insert(t);
        }
        for p in &domain.predicates {
            c.predicates.entry(p.name.as_str()).or_insert(p);
        }
        for f in &domain.functions {
            c.functions.entry(f.name.as_str()).or_insert(f);
        }
        for k in &domain.constants {
            c.objects.entry(k.name.as_str()).or_insert((k, true));
        }
        if let Some(problem) = problem {
            for o in &problem.objects {
                c.objects.entry(o.name.as_str()).or_insert((o, false));
            }
        }
        c
    }

    /// Records `name` in `seen`; a name seen before gets the error `message` at this
    /// spelling, with `first_label` at the first one.
    fn declared_once<'n>(
        &mut self,
        seen: &mut HashMap<&'n str, Span>,
        name: &'n Name,
        first_label: &str,
        message: impl FnOnce() -> String,
    ) {
        if let Some(&first) = seen.get(name.as_str()) {
            self.diags.push(
                Diagnostic::error(self.file, name.span, message()).with_label(
                    self.file,
                    first,
                    first_label,
                ),
            );
        } else {
            seen.insert(name.as_str(), name.span);
        }
    }

    fn error(&mut self, span: Span, message: impl Into<String>) -> &mut Diagnostic {
        self.diags
            .push_mut(Diagnostic::error(self.file, span, message))
    }

    fn domain_label(&self, d: &mut Diagnostic, span: Span, text: &str) {
        d.labels.push(crate::diagnostic::Label {
            file: Arc::clone(&self.domain.source),
            span,
            message: text.to_owned(),
        });
    }

    fn uses(&mut self, req: RequirementKind, span: Span, what: impl Into<String>) {
        if !self.used.iter().any(|(r, ..)| *r == req) {
            self.used
                .push((req, Arc::clone(self.file), span, what.into()));
        }
    }

    fn requirement_warnings(&mut self, declared: &[Requirement], kind: &str) {
        let has = |req: RequirementKind| declared.iter().any(|r| r.kind.expansion().contains(&req));
        let used = std::mem::take(&mut self.used);
        for (req, file, span, what) in used {
            let satisfied = match req {
                // Numeric fluents: `:fluents`, `:numeric-fluents` or, for cost counters,
                // `:action-costs` all make functions available.
                RequirementKind::NumericFluents => {
                    has(RequirementKind::NumericFluents) || has(RequirementKind::ActionCosts)
                }
                other => has(other),
            };
            // An undeclared `:strips` is the PDDL default; never warn about it.
            if satisfied || req == RequirementKind::Strips {
                continue;
            }
            self.diags.push(
                Diagnostic::warning(
                    &file,
                    span,
                    format!(
                        "{what} needs the requirement `{}`, which {} does not declare",
                        req.keyword(),
                        if kind == "domain" {
                            "this domain"
                        } else {
                            "neither the domain nor this problem"
                        }
                    ),
                )
                .with_note(format!("add `{}` to `(:requirements ...)`", req.keyword())),
            );
        }
    }

    // ---- declarations ----------------------------------------------------------------------

    fn declarations(&mut self) {
        let d = self.domain;
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for t in &d.types {
            self.declared_once(&mut seen, &t.name, "first declared here", || {
                format!("type `{}` is declared twice", t.name)
            });
            self.type_ref(&t.ty);
            self.uses(RequirementKind::Typing, t.name.span, "declaring types");
        }
        for t in &d.types {
            if d.parents_of(t.name.as_str())
                .iter()
                .any(|p| *p != "object" && d.is_subtype(p, t.name.as_str()))
                && seen.get(t.name.as_str()) == Some(&t.name.span)
            {
                self.error(
                    t.name.span,
                    format!(
                        "type `{}` is its own ancestor: the `:types` hierarchy has a cycle",
                        t.name
                    ),
                );
            }
        }
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for k in &d.constants {
            self.declared_once(&mut seen, &k.name, "first declared here", || {
                format!("constant `{}` is declared twice", k.name)
            });
            self.type_ref(&k.ty);
        }
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for p in &d.predicates {
            self.declared_once(&mut seen, &p.name, "first declared here", || {
                format!("predicate `{}` is declared twice", p.name)
            });
            self.parameters(&p.parameters, &format!("predicate `{}`", p.name));
        }
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for f in &d.functions {
            self.declared_once(&mut seen, &f.name, "first declared here", || {
                format!("function `{}` is declared twice", f.name)
            });
            if let Some(p) = self.predicates.get(f.name.as_str()) {
                let span = p.name.span;
                self.diags.push(
                    Diagnostic::error(
                        self.file,
                        f.name.span,
                        format!(
                            "`{}` is declared both as a predicate and as a function",
                            f.name
                        ),
                    )
                    .with_label(
                        self.file,
                        span,
                        "declared as a predicate here",
                    ),
                );
            }
            self.parameters(&f.parameters, &format!("function `{}`", f.name));
            if let FunctionType::Object(ty) = &f.ty {
                self.error(
                    f.span,
                    format!("not supported: object fluents (function `{}` has type `{ty}`); functions are numeric", f.name),
                );
            }
            self.uses(
                RequirementKind::NumericFluents,
                f.name.span,
                format!("the function `{}`", f.name),
            );
        }
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for a in &d.actions {
            self.declared_once(&mut seen, &a.name, "first defined here", || {
                format!("action `{}` is defined twice", a.name)
            });
        }
    }

    fn type_ref(&mut self, ty: &TypeRef) {
        for name in ty.names() {
            self.uses(RequirementKind::Typing, name.span, "a typed list");
            if name.as_str() != "object" && !self.types.contains_key(name.as_str()) {
                let hint = suggestion(name.as_str(), self.types.keys().copied());
                let d = self.error(
                    name.span,
                    format!("type `{name}` is not declared in this domain"),
                );
                match hint {
                    Some(h) => d.notes.push(h),
                    None => d.notes.push("declare it in `(:types ...)`".to_owned()),
                }
            }
        }
    }

    /// Parameter or quantifier list: declared types, no name twice.
    fn parameters(&mut self, params: &[TypedName], owner: &str) {
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for p in params {
            self.declared_once(&mut seen, &p.name, "first declared here", || {
                format!("parameter `{}` is declared twice in {owner}", p.name)
            });
            if p.name.as_str() == "?duration" {
                self.error(
                    p.name.span,
                    "`?duration` is reserved for the duration of a durative action",
                );
            }
            self.type_ref(&p.ty);
        }
    }

    // ---- actions ---------------------------------------------------------------------------

    fn action(&mut self, action: &'a Action) {
        self.parameters(&action.parameters, &format!("action `{}`", action.name));
        let mut scope: Vec<&'a TypedName> = action.parameters.iter().collect();
        let ctx = Context {
            action: Some(&action.name),
            durative: action.is_durative(),
            timed: false,
            below_connective: false,
            goal: false,
            init: false,
        };
        match &action.body {
            ActionBody::Instant {
                precondition,
                effect,
            } => {
                if let Some(c) = precondition {
                    self.condition(c, &mut scope, ctx);
                }
                if let Some(e) = effect {
                    self.effect(e, &mut scope, ctx);
                }
            }
            ActionBody::Durative {
                duration,
                condition,
                effect,
            } => {
                self.uses(
                    RequirementKind::DurativeActions,
                    action.name.span,
                    format!("the durative action `{}`", action.name),
                );
                for d in duration {
                    if d.op != CompareOp::Eq {
                        self.uses(
                            RequirementKind::DurationInequalities,
                            d.span,
                            "a duration inequality",
                        );
                    }
                    let ctx = Context { timed: true, ..ctx };
                    self.num_expr(&d.value, &scope, ctx);
                }
                if let Some(c) = condition {
                    self.condition(c, &mut scope, ctx);
                }
                if let Some(e) = effect {
                    self.effect(e, &mut scope, ctx);
                }
            }
        }
    }

    fn timed_rules(&mut self, span: Span, time: TimeSpec, ctx: Context<'a>) -> bool {
        if !ctx.durative {
            let msg = if ctx.goal {
                format!(
                    "`{time}` cannot be used in a goal: time specifiers belong to durative actions"
                )
            } else {
                let action = ctx
                    .action
                    .map_or_else(String::new, |a| format!(" (`{a}` is an `:action`)"));
                format!("`{time}` can only be used in a `:durative-action`{action}")
            };
            self.error(span, msg);
            return false;
        }
        if ctx.timed {
            self.error(
                span,
                format!("`{time}` is inside another time specifier: time specifiers do not nest"),
            );
            return false;
        }
        if ctx.below_connective {
            self.error(
                span,
                format!("`{time}` must apply to the whole condition it guards: write it outside `or`, `not`, `imply` and `exists`, directly under the action's `and`"),
            );
            return false;
        }
        true
    }

    fn untimed_in_durative(&mut self, span: Span, ctx: Context<'a>, effect: bool) -> bool {
        if ctx.durative && !ctx.timed {
            let msg = if effect {
                "in a durative action every effect needs a time specifier: write `(at start ...)` or `(at end ...)`"
            } else {
                "in a durative action every condition needs a time specifier: write `(at start ...)`, `(at end ...)` or `(over all ...)`"
            };
            self.error(span, msg);
            return false;
        }
        true
    }

    fn condition(&mut self, c: &'a Condition, scope: &mut Vec<&'a TypedName>, ctx: Context<'a>) {
        let connective = Context {
            below_connective: true,
            ..ctx
        };
        match &c.kind {
            ConditionKind::And(parts) => {
                for p in parts {
                    self.condition(p, scope, ctx);
                }
            }
            ConditionKind::Or(parts) => {
                self.uses(RequirementKind::DisjunctivePreconditions, c.span, "`or`");
                for p in parts {
                    self.condition(p, scope, connective);
                }
            }
            ConditionKind::Not(inner) => {
                match inner.kind {
                    ConditionKind::Equal(..) => {}
                    _ => self.uses(
                        RequirementKind::NegativePreconditions,
                        c.span,
                        "a negative condition `not`",
                    ),
                }
                self.condition(inner, scope, connective);
            }
            ConditionKind::Imply(a, b) => {
                self.uses(RequirementKind::DisjunctivePreconditions, c.span, "`imply`");
                self.condition(a, scope, connective);
                self.condition(b, scope, connective);
            }
            ConditionKind::Exists(vars, body) | ConditionKind::Forall(vars, body) => {
                let (req, word) = if matches!(c.kind, ConditionKind::Exists(..)) {
                    (RequirementKind::ExistentialPreconditions, "exists")
                } else {
                    (RequirementKind::UniversalPreconditions, "forall")
                };
                self.uses(req, c.span, format!("`{word}` in a condition"));
                self.parameters(vars, &format!("`{word}`"));
                let depth = scope.len();
                scope.extend(vars.iter());
                // `forall` may wrap timed conditions in a durative action; `exists` may not.
                let inner = if word == "exists" { connective } else { ctx };
                self.condition(body, scope, inner);
                scope.truncate(depth);
            }
            ConditionKind::Atom(atom) => {
                if self.untimed_in_durative(c.span, ctx, false) {
                    self.atom(atom, scope, ctx);
                }
            }
            ConditionKind::Equal(a, b) => {
                self.uses(RequirementKind::Equality, c.span, "`=` between objects");
                if self.untimed_in_durative(c.span, ctx, false) {
                    self.term(a, scope, ctx);
                    self.term(b, scope, ctx);
                }
            }
            ConditionKind::Compare(_, a, b) => {
                self.uses(
                    RequirementKind::NumericFluents,
                    c.span,
                    "a numeric comparison",
                );
                if self.untimed_in_durative(c.span, ctx, false) {
                    self.num_expr(a, scope, ctx);
                    self.num_expr(b, scope, ctx);
                }
            }
            ConditionKind::Timed(time, inner) => {
                if self.timed_rules(Span::new(c.span.start, inner.span.start), *time, ctx) {
                    self.condition(inner, scope, Context { timed: true, ..ctx });
                }
            }
        }
    }

    fn effect(&mut self, e: &'a Effect, scope: &mut Vec<&'a TypedName>, ctx: Context<'a>) {
        match &e.kind {
            EffectKind::And(parts) => {
                for p in parts {
                    self.effect(p, scope, ctx);
                }
            }
            EffectKind::Add(atom) | EffectKind::Delete(atom) => {
                if self.untimed_in_durative(e.span, ctx, true) {
                    self.atom(atom, scope, ctx);
                }
            }
            EffectKind::Forall(vars, body) => {
                self.uses(
                    RequirementKind::ConditionalEffects,
                    e.span,
                    "`forall` in an effect",
                );
                self.parameters(vars, "`forall`");
                let depth = scope.len();
                scope.extend(vars.iter());
                self.effect(body, scope, ctx);
                scope.truncate(depth);
            }
            EffectKind::When(cond, body) => {
                self.uses(RequirementKind::ConditionalEffects, e.span, "`when`");
                // A durative `when` times its condition and its effect separately:
                // `(when (at start c) (at end e))`; inside a timed effect it is untimed.
                self.condition(cond, scope, ctx);
                self.effect(body, scope, ctx);
            }
            EffectKind::Update(_, target, value) => {
                self.uses(RequirementKind::NumericFluents, e.span, "a numeric effect");
                if self.untimed_in_durative(e.span, ctx, true) {
                    self.fluent(target, scope, ctx);
                    self.num_expr(value, scope, ctx);
                }
            }
            EffectKind::Timed(time, inner) => {
                if self.timed_rules(Span::new(e.span.start, inner.span.start), *time, ctx) {
                    self.effect(inner, scope, Context { timed: true, ..ctx });
                }
            }
        }
    }

    fn num_expr(&mut self, n: &'a NumExpr, scope: &[&'a TypedName], ctx: Context<'a>) {
        match &n.kind {
            NumExprKind::Number(_) => {}
            NumExprKind::Fluent(f) => self.fluent(f, scope, ctx),
            NumExprKind::Duration => {
                if !ctx.durative {
                    self.error(
                        n.span,
                        "`?duration` can only be used inside a durative action",
                    );
                }
            }
            NumExprKind::TotalTime => {
                if ctx.action.is_some() || ctx.goal {
                    self.error(n.span, "`total-time` can only be used in a `:metric`");
                }
            }
            NumExprKind::Binary(_, a, b) => {
                self.num_expr(a, scope, ctx);
                self.num_expr(b, scope, ctx);
            }
            NumExprKind::Neg(a) => self.num_expr(a, scope, ctx),
        }
    }

    fn atom(&mut self, atom: &'a Atom, scope: &[&'a TypedName], ctx: Context<'a>) {
        let Some(decl) = self.predicates.get(atom.predicate.as_str()).copied() else {
            let hint = suggestion(atom.predicate.as_str(), self.predicates.keys().copied());
            let is_function = self
                .functions
                .get(atom.predicate.as_str())
                .map(|f| f.name.span);
            let name = &atom.predicate;
            let written = self.file.slice(atom.span).to_owned();
            let d = self.error(
                name.span,
                format!("predicate `{name}` is not declared in this domain"),
            );
            if is_function.is_some() && ctx.init {
                d.notes.push(format!(
                    "`{name}` is a function: give it an initial value with `(= {written} NUMBER)`"
                ));
            } else if is_function.is_some() {
                d.notes.push(format!(
                    "`{name}` is a function: compare or update its value, e.g. `(> ({name} ...) 0)`"
                ));
            } else if let Some(h) = hint {
                d.notes.push(h);
            }
            return;
        };
        self.arguments(
            &atom.predicate,
            "predicate",
            &decl.parameters,
            decl.name.span,
            &atom.args,
            atom.span,
            scope,
            ctx,
        );
    }

    fn fluent(&mut self, f: &'a FluentRef, scope: &[&'a TypedName], ctx: Context<'a>) {
        let Some(decl) = self.functions.get(f.function.as_str()).copied() else {
            let hint = suggestion(f.function.as_str(), self.functions.keys().copied());
            let is_predicate = self.predicates.contains_key(f.function.as_str());
            let name = &f.function;
            let d = self.error(
                name.span,
                format!("function `{name}` is not declared in this domain"),
            );
            if is_predicate {
                d.notes.push(format!(
                    "`{name}` is a predicate, which is true or false, not a number"
                ));
            } else if let Some(h) = hint {
                d.notes.push(h);
            }
            return;
        };
        self.arguments(
            &f.function,
            "function",
            &decl.parameters,
            decl.name.span,
            &f.args,
            f.span,
            scope,
            ctx,
        );
    }

    #[allow(clippy::too_many_arguments)]
    fn arguments(
        &mut self,
        name: &Name,
        kind: &str,
        params: &'a [TypedName],
        decl_span: Span,
        args: &'a [Term],
        use_span: Span,
        scope: &[&'a TypedName],
        ctx: Context<'a>,
    ) {
        if params.len() != args.len() {
            let (n, m) = (params.len(), args.len());
            let verb = if m == 1 { "is" } else { "are" };
            let mut d = Diagnostic::error(
                self.file,
                use_span,
                format!(
                    "{kind} `{name}` takes {n} argument{}, but {m} {verb} given here",
                    plural(n)
                ),
            );
            self.domain_label(&mut d, decl_span, "declared here");
            self.diags.push(d);
        }
        for (index, (param, arg)) in params.iter().zip(args).enumerate() {
            let Some(arg_ty) = self.term(arg, scope, ctx) else {
                continue;
            };
            let compatible = match arg {
                // A variable's type may be wider than the slot (grounding then skips the
                // objects that do not fit), but never disjoint from it.
                Term::Variable(_) => self.overlaps(arg_ty, &param.ty),
                Term::Name(_) => self.fits(arg_ty, &param.ty),
            };
            if !compatible {
                let mut d = Diagnostic::error(
                    self.file,
                    arg.span(),
                    format!(
                        "argument {} of `{name}` must be of type `{}`, but `{}` is of type `{arg_ty}`",
                        index + 1,
                        param.ty,
                        arg.name()
                    ),
                );
                self.domain_label(&mut d, param.name.span, "the parameter is declared here");
                self.diags.push(d);
            }
        }
        for arg in args.iter().skip(params.len()) {
            self.term(arg, scope, ctx);
        }
    }

    /// `sub` is `sup` or a descendant of it (undeclared types only fit `object`).
    fn is_subtype(&self, sub: &str, sup: &str) -> bool {
        sup == "object"
            || sub == sup
            || self
                .ancestors
                .get(sub)
                .is_some_and(|all| all.contains(&sup))
    }

    /// Every type a value may have fits the slot (see [`Domain::type_matches`]).
    fn fits(&self, value: &TypeRef, slot: &TypeRef) -> bool {
        let object = [Name::new("object", Span::default())];
        let values = if matches!(value, TypeRef::Implicit) {
            &object[..]
        } else {
            value.names()
        };
        let slots = if matches!(slot, TypeRef::Implicit) {
            &object[..]
        } else {
            slot.names()
        };
        values.iter().all(|v| {
            slots
                .iter()
                .any(|s| self.is_subtype(v.as_str(), s.as_str()))
        })
    }

    /// Some type of `a` and some type of `b` are related: a variable of type `a` may hold
    /// a value that fits a slot of type `b`.
    fn overlaps(&self, a: &TypeRef, b: &TypeRef) -> bool {
        let object = [Name::new("object", Span::default())];
        let a = if matches!(a, TypeRef::Implicit) {
            &object[..]
        } else {
            a.names()
        };
        let b = if matches!(b, TypeRef::Implicit) {
            &object[..]
        } else {
            b.names()
        };
        a.iter().any(|x| {
            b.iter().any(|y| {
                self.is_subtype(x.as_str(), y.as_str()) || self.is_subtype(y.as_str(), x.as_str())
            })
        })
    }

    /// Resolve a term; its type, or `None` (after reporting) if it is not declared.
    fn term(
        &mut self,
        term: &'a Term,
        scope: &[&'a TypedName],
        ctx: Context<'a>,
    ) -> Option<&'a TypeRef> {
        match term {
            Term::Variable(v) => {
                if let Some(binding) = scope.iter().rev().find(|b| b.name == *v) {
                    return Some(&binding.ty);
                }
                let msg = match ctx.action {
                    Some(action) => format!(
                        "variable `{v}` is not bound here: it is neither a parameter of action `{action}` nor introduced by an enclosing `forall` or `exists`"
                    ),
                    None => format!(
                        "variable `{v}` is not bound here: a goal can only use variables introduced by `forall` or `exists`"
                    ),
                };
                let hint = suggestion(v.as_str(), scope.iter().map(|b| b.name.as_str()));
                let d = self.error(v.span, msg);
                d.notes.extend(hint);
                None
            }
            Term::Name(n) => {
                if let Some((decl, _)) = self.objects.get(n.as_str()) {
                    return Some(&decl.ty);
                }
                let in_problem = !Arc::ptr_eq(self.file, &self.domain.source);
                let msg = if in_problem {
                    format!(
                        "object `{n}` is not declared in this problem or as a constant of its domain"
                    )
                } else {
                    format!("constant `{n}` is not declared in this domain")
                };
                let hint = suggestion(n.as_str(), self.objects.keys().copied());
                let d = self.error(n.span, msg);
                match hint {
                    Some(h) => d.notes.push(h),
                    None if !in_problem => d.notes.push(format!(
                        "declare it in `(:constants ...)`, or make it a parameter `?{n}`"
                    )),
                    None => d.notes.push("declare it in `(:objects ...)`".to_owned()),
                }
                None
            }
        }
    }

    // ---- problems --------------------------------------------------------------------------

    fn problem(&mut self, problem: &'a Problem) {
        if problem.domain_name != self.domain.name {
            let mut d = Diagnostic::error(
                self.file,
                problem.domain_name.span,
                format!(
                    "this problem is for domain `{}`, but the domain given is `{}`",
                    problem.domain_name, self.domain.name
                ),
            );
            self.domain_label(&mut d, self.domain.name.span, "the domain's name");
            self.diags.push(d);
        }
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for o in &problem.objects {
            self.declared_once(&mut seen, &o.name, "first declared here", || {
                format!("object `{}` is declared twice", o.name)
            });
            if let Some(k) = self.domain.constants.iter().find(|k| k.name == o.name) {
                let mut d = Diagnostic::warning(
                    self.file,
                    o.name.span,
                    format!(
                        "object `{}` is also a constant of the domain; the constant's type is used",
                        o.name
                    ),
                );
                self.domain_label(&mut d, k.name.span, "the constant");
                self.diags.push(d);
            }
            self.type_ref(&o.ty);
        }
        let ctx = Context {
            action: None,
            durative: false,
            timed: false,
            below_connective: false,
            goal: true,
            init: false,
        };
        let init_ctx = Context { init: true, ..ctx };
        let mut values: HashMap<(String, Vec<String>), (f64, Span)> = HashMap::new();
        let mut facts: HashMap<(&str, Vec<&str>), Span> = HashMap::new();
        for item in &problem.init {
            match &item.kind {
                InitKind::Fact(atom) => {
                    self.atom(atom, &[], init_ctx);
                    let key = (
                        atom.predicate.as_str(),
                        atom.args.iter().map(|a| a.name().as_str()).collect(),
                    );
                    if let Some(first) = facts.get(&key) {
                        let text = self.file.slice(atom.span).to_owned();
                        self.diags.push(
                            Diagnostic::warning(
                                self.file,
                                atom.span,
                                format!("`{text}` is listed twice in `:init`"),
                            )
                            .with_label(
                                self.file,
                                *first,
                                "first listed here",
                            ),
                        );
                    } else {
                        facts.insert(key, atom.span);
                    }
                }
                InitKind::Timed { atom, .. } => {
                    self.uses(
                        RequirementKind::TimedInitialLiterals,
                        item.span,
                        "a timed initial literal",
                    );
                    self.atom(atom, &[], init_ctx);
                }
                InitKind::Value(fluent, value) => {
                    self.uses(
                        RequirementKind::NumericFluents,
                        item.span,
                        "an initial fluent value",
                    );
                    self.fluent(fluent, &[], init_ctx);
                    let key = (
                        fluent.function.text.clone(),
                        fluent.args.iter().map(|a| a.name().text.clone()).collect(),
                    );
                    if let Some((old, first)) = values.get(&key) {
                        let (old, first) = (*old, *first);
                        let text = self.file.slice(fluent.span).to_owned();
                        let msg = if old == *value {
                            format!("`{text}` is given an initial value twice")
                        } else {
                            format!("`{text}` is given two initial values, {old} and {value}")
                        };
                        self.diags
                            .push(Diagnostic::error(self.file, item.span, msg).with_label(
                                self.file,
                                first,
                                "first given here",
                            ));
                    } else {
                        values.insert(key, (*value, item.span));
                    }
                }
            }
        }
        let mut scope = Vec::new();
        self.condition(&problem.goal, &mut scope, ctx);
        if let Some(metric) = &problem.metric {
            let ctx = Context { goal: false, ..ctx };
            self.num_expr(&metric.expr, &[], ctx);
            if !matches!(metric.expr.kind, NumExprKind::TotalTime) {
                self.uses(
                    RequirementKind::NumericFluents,
                    metric.span,
                    "a metric over fluents",
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// The checker's precomputed ancestor table agrees with walking the hierarchy
    /// ([`Domain::is_subtype`]) for every pair of types, `either` and implicit included.
    #[test]
    fn ancestor_table_agrees_with_the_hierarchy() {
        let text = "(define (domain t) (:requirements :typing)
            (:types truck airplane - vehicle package vehicle - physobj
                    airport location - place city place physobj - object
                    amphibian - (either truck airplane) loop1 - loop2 loop2 - loop1))";
        let domain = crate::parse_domain(text, "t.pddl").unwrap();
        let checker = Checker::new(&domain, &domain.source, None);
        let mut names: Vec<&str> = domain.types.iter().map(|t| t.name.as_str()).collect();
        names.extend(["object", "undeclared"]);
        let refs: Vec<TypeRef> = names
            .iter()
            .map(|n| TypeRef::Named(Name::new(n, Span::default())))
            .chain([
                TypeRef::Implicit,
                TypeRef::Either(
                    vec![
                        Name::new("truck", Span::default()),
                        Name::new("city", Span::default()),
                    ],
                    Span::default(),
                ),
            ])
            .collect();
        for a in &names {
            for b in &names {
                assert_eq!(
                    checker.is_subtype(a, b),
                    domain.is_subtype(a, b),
                    "{a} <: {b}"
                );
            }
        }
        for a in &refs {
            for b in &refs {
                assert_eq!(
                    checker.fits(a, b),
                    domain.type_matches(a, b),
                    "{a} fits {b}"
                );
            }
        }
        assert!(checker.is_subtype("amphibian", "vehicle"));
        assert!(!checker.is_subtype("vehicle", "amphibian"));
        assert!(checker.overlaps(
            &TypeRef::Named(Name::new("vehicle", Span::default())),
            &TypeRef::Named(Name::new("truck", Span::default()))
        ));
        assert!(!checker.overlaps(
            &TypeRef::Named(Name::new("city", Span::default())),
            &TypeRef::Named(Name::new("truck", Span::default()))
        ));
    }
}
