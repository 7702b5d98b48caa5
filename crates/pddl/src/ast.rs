//! The PDDL 2.1 abstract syntax tree produced by [`parse_domain`](crate::parse_domain) and
//! [`parse_problem`](crate::parse_problem).
//!
//! # How to read it (for grounding)
//!
//! * **Names.** Every identifier is a [`Name`]: [`Name::text`] is lower-cased (PDDL names are
//!   case-insensitive; compare and hash on it), [`Name::original`] is the spelling in the
//!   file (use it in messages), [`Name::span`] locates it. Variables keep their `?`:
//!   the parameter `?From` has `text == "?from"`.
//! * **Spans.** Every node has a [`Span`] (byte range) into the [`SourceFile`] held by
//!   [`Domain::source`] / [`Problem::source`]. To report a problem found while grounding,
//!   build a [`Diagnostic`](crate::Diagnostic) with that file and the node's span.
//! * **Types.** [`Domain::types`] lists each declared type with its parent; `object` is
//!   implicit and is the parent of any type declared without one. A typed list entry
//!   ([`TypedName`]) carries a [`TypeRef`]: [`TypeRef::Implicit`] (no `- type` given, i.e.
//!   `object`), one named type, or `(either a b)` (a value of any of the named types).
//!   [`Domain::is_subtype`] answers "may a value of type `a` fill a slot of type `b`";
//!   [`Domain::type_matches`] does the same for a [`TypeRef`] (with `either`).
//! * **Actions.** [`Domain::actions`] holds both kinds. [`ActionBody::Instant`] is a PDDL
//!   `:action` (precondition, effect). [`ActionBody::Durative`] is a `:durative-action`:
//!   its duration is a conjunction of [`DurationConstraint`]s (`(= ?duration 100)`, or
//!   `(<= ?duration e)` / `(>= ?duration e)` with `:duration-inequalities`), its
//!   condition and effect use the same [`Condition`] and [`Effect`] trees as instantaneous
//!   actions, with [`ConditionKind::Timed`] / [`EffectKind::Timed`] nodes for
//!   `at start`, `at end` and `over all` (only ever directly under the action or under
//!   `and`/`forall`/`when`: the checker rejects them elsewhere, and requires one above
//!   every atom, comparison and update of a durative action; the parser rejects
//!   `over all` in effects). Inside durative actions [`NumExprKind::Duration`] stands for
//!   `?duration`.
//! * **Conditions.** [`ConditionKind`]: `and`, `or`, `not`, `imply`, `exists`, `forall`,
//!   atoms, object equality `(= ?a ?b)` ([`ConditionKind::Equal`], both sides terms) and
//!   numeric comparisons ([`ConditionKind::Compare`], at least one side numeric: a number,
//!   a fluent `(f ...)`, an arithmetic expression or `?duration`). An empty `()` condition
//!   is `And(vec![])`, i.e. true.
//! * **Effects.** [`EffectKind`]: `and`, add (`(p ...)`), delete (`(not (p ...))`),
//!   `forall`, `when`, numeric updates (`assign`, `increase`, `decrease`, `scale-up`,
//!   `scale-down` of a fluent by an expression). An empty `()` effect is `And(vec![])`.
//! * **Numbers.** [`NumExpr`] holds numbers as `f64`, fluents ([`FluentRef`]), `?duration`,
//!   `total-time` (metrics only) and `+ - * /` (n-ary `+` and `*` are folded to the left;
//!   unary minus is [`NumExprKind::Neg`]).
//! * **Objects.** The objects of a task are [`Problem::objects`] plus
//!   [`Domain::constants`]; an object that repeats a constant's name gets a warning,
//!   and the constant's declaration (and type) is the one that counts.
//! * **Problems.** [`Problem::init`] lists facts, fluent values `(= (f a b) 3)` and timed
//!   initial literals `(at 10 (p))` / `(at 10 (not (p)))`; everything not listed is false
//!   (closed world) and fluents not listed are undefined. [`Problem::goal`] is a
//!   [`Condition`]; [`Problem::metric`] is `minimize`/`maximize` of a [`NumExpr`].
//!
//! The parser checks syntax only; [`crate::check_domain`] and [`crate::check_problem`]
//! check names, arities, scopes and requirements. Grounding should only be given trees
//! that passed both (then every name resolves and every variable is bound).

use crate::source::{SourceFile, Span};
use std::fmt;
use std::sync::Arc;

/// An identifier: lower-cased text for comparison, original spelling for messages.
#[derive(Debug, Clone)]
pub struct Name {
    /// Lower-cased: compare, hash and ground on this.
    pub text: String,
    /// As written in the file.
    pub original: String,
    /// Where it is written.
    pub span: Span,
}

impl Name {
    /// A name from its spelling in the file.
    pub fn new(original: &str, span: Span) -> Self {
        Name {
            text: original.to_lowercase(),
            original: original.to_owned(),
            span,
        }
    }

    /// The lower-cased text.
    pub fn as_str(&self) -> &str {
        &self.text
    }

    /// True for a variable (`?x`).
    pub fn is_variable(&self) -> bool {
        self.text.starts_with('?')
    }
}

/// Names are equal when their lower-cased texts are; spelling and position do not matter.
impl PartialEq for Name {
    fn eq(&self, other: &Self) -> bool {
        self.text == other.text
    }
}

impl Eq for Name {}

impl std::hash::Hash for Name {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.text.hash(state);
    }
}

impl fmt::Display for Name {
    /// The original spelling.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.original)
    }
}

/// A PDDL requirement flag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[allow(missing_docs)] // each variant is the requirement of the same name
pub enum RequirementKind {
    Strips,
    Typing,
    NegativePreconditions,
    DisjunctivePreconditions,
    Equality,
    ExistentialPreconditions,
    UniversalPreconditions,
    QuantifiedPreconditions,
    ConditionalEffects,
    Adl,
    Fluents,
    NumericFluents,
    ObjectFluents,
    DurativeActions,
    DurationInequalities,
    ContinuousEffects,
    TimedInitialLiterals,
    ActionCosts,
    DerivedPredicates,
    Preferences,
    Constraints,
}

impl RequirementKind {
    /// Every requirement with its PDDL keyword.
    pub const ALL: &'static [(RequirementKind, &'static str)] = &[
        (RequirementKind::Strips, ":strips"),
        (RequirementKind::Typing, ":typing"),
        (
            RequirementKind::NegativePreconditions,
            ":negative-preconditions",
        ),
        (
            RequirementKind::DisjunctivePreconditions,
            ":disjunctive-preconditions",
        ),
        (RequirementKind::Equality, ":equality"),
        (
            RequirementKind::ExistentialPreconditions,
            ":existential-preconditions",
        ),
        (
            RequirementKind::UniversalPreconditions,
            ":universal-preconditions",
        ),
        (
            RequirementKind::QuantifiedPreconditions,
            ":quantified-preconditions",
        ),
        (RequirementKind::ConditionalEffects, ":conditional-effects"),
        (RequirementKind::Adl, ":adl"),
        (RequirementKind::Fluents, ":fluents"),
        (RequirementKind::NumericFluents, ":numeric-fluents"),
        (RequirementKind::ObjectFluents, ":object-fluents"),
        (RequirementKind::DurativeActions, ":durative-actions"),
        (
            RequirementKind::DurationInequalities,
            ":duration-inequalities",
        ),
        (RequirementKind::ContinuousEffects, ":continuous-effects"),
        (
            RequirementKind::TimedInitialLiterals,
            ":timed-initial-literals",
        ),
        (RequirementKind::ActionCosts, ":action-costs"),
        (RequirementKind::DerivedPredicates, ":derived-predicates"),
        (RequirementKind::Preferences, ":preferences"),
        (RequirementKind::Constraints, ":constraints"),
    ];

    /// The keyword, e.g. `:typing`.
    pub fn keyword(self) -> &'static str {
        RequirementKind::ALL
            .iter()
            .find(|(k, _)| *k == self)
            .map_or("", |(_, s)| s)
    }

    /// The requirement for a keyword (case-insensitive, with the colon).
    pub fn from_keyword(word: &str) -> Option<Self> {
        RequirementKind::ALL
            .iter()
            .find(|(_, s)| s.eq_ignore_ascii_case(word))
            .map(|(k, _)| *k)
    }

    /// The requirements this one implies, itself included (`:adl` implies `:typing`, ...).
    pub fn expansion(self) -> &'static [RequirementKind] {
        use RequirementKind as R;
        match self {
            R::Adl => &[
                R::Adl,
                R::Strips,
                R::Typing,
                R::NegativePreconditions,
                R::DisjunctivePreconditions,
                R::Equality,
                R::QuantifiedPreconditions,
                R::ExistentialPreconditions,
                R::UniversalPreconditions,
                R::ConditionalEffects,
            ],
            R::QuantifiedPreconditions => &[
                R::QuantifiedPreconditions,
                R::ExistentialPreconditions,
                R::UniversalPreconditions,
            ],
            R::Fluents => &[R::Fluents, R::NumericFluents, R::ObjectFluents],
            R::Strips => &[R::Strips],
            R::Typing => &[R::Typing],
            R::NegativePreconditions => &[R::NegativePreconditions],
            R::DisjunctivePreconditions => &[R::DisjunctivePreconditions],
            R::Equality => &[R::Equality],
            R::ExistentialPreconditions => &[R::ExistentialPreconditions],
            R::UniversalPreconditions => &[R::UniversalPreconditions],
            R::ConditionalEffects => &[R::ConditionalEffects],
            R::NumericFluents => &[R::NumericFluents],
            R::ObjectFluents => &[R::ObjectFluents],
            R::DurativeActions => &[R::DurativeActions],
            R::DurationInequalities => &[R::DurationInequalities],
            R::ContinuousEffects => &[R::ContinuousEffects],
            R::TimedInitialLiterals => &[R::TimedInitialLiterals],
            R::ActionCosts => &[R::ActionCosts],
            R::DerivedPredicates => &[R::DerivedPredicates],
            R::Preferences => &[R::Preferences],
            R::Constraints => &[R::Constraints],
        }
    }
}

/// One `:requirements` entry.
#[derive(Debug, Clone, PartialEq)]
pub struct Requirement {
    /// Which requirement.
    pub kind: RequirementKind,
    /// The keyword in the file.
    pub span: Span,
}

/// The type part of a typed-list entry.
#[derive(Debug, Clone, PartialEq)]
pub enum TypeRef {
    /// No `- type` was written: the entry is of type `object`.
    Implicit,
    /// `- name`.
    Named(Name),
    /// `- (either a b ...)`: any of the named types.
    Either(Vec<Name>, Span),
}

impl TypeRef {
    /// The named types (`object` for [`TypeRef::Implicit`] is not listed: empty slice).
    pub fn names(&self) -> &[Name] {
        match self {
            TypeRef::Implicit => &[],
            TypeRef::Named(n) => std::slice::from_ref(n),
            TypeRef::Either(ns, _) => ns,
        }
    }
}

impl fmt::Display for TypeRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TypeRef::Implicit => f.write_str("object"),
            TypeRef::Named(n) => write!(f, "{n}"),
            TypeRef::Either(ns, _) => {
                f.write_str("(either")?;
                for n in ns {
                    write!(f, " {n}")?;
                }
                f.write_str(")")
            }
        }
    }
}

/// A name (type, constant, object or variable) with its declared type.
#[derive(Debug, Clone, PartialEq)]
pub struct TypedName {
    /// The declared name (`?v`, `r`, `robot`).
    pub name: Name,
    /// Its type; for a `:types` entry, its parent type.
    pub ty: TypeRef,
}

/// `(name ?p - t ...)` in `:predicates`.
#[derive(Debug, Clone, PartialEq)]
pub struct PredicateDecl {
    /// The predicate's name.
    pub name: Name,
    /// Its parameters.
    pub parameters: Vec<TypedName>,
    /// The whole `( ... )`.
    pub span: Span,
}

/// The declared value type of a function.
#[derive(Debug, Clone, PartialEq)]
pub enum FunctionType {
    /// `- number`, or nothing written (PDDL 2.1 functions are numeric).
    Number,
    /// `- some-type` (object fluents): parsed, refused by the checker as not supported.
    Object(TypeRef),
}

/// `(name ?p - t ...)` in `:functions`.
#[derive(Debug, Clone, PartialEq)]
pub struct FunctionDecl {
    /// The function's name.
    pub name: Name,
    /// Its parameters.
    pub parameters: Vec<TypedName>,
    /// Its value type.
    pub ty: FunctionType,
    /// The whole `( ... )`.
    pub span: Span,
}

/// A term: an object/constant name or a variable.
#[derive(Debug, Clone, PartialEq)]
pub enum Term {
    /// A constant (domain) or object (problem).
    Name(Name),
    /// `?x`.
    Variable(Name),
}

impl Term {
    /// The name, whichever kind.
    pub fn name(&self) -> &Name {
        match self {
            Term::Name(n) | Term::Variable(n) => n,
        }
    }

    /// Where it is written.
    pub fn span(&self) -> Span {
        self.name().span
    }
}

/// `(predicate term ...)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Atom {
    /// The predicate.
    pub predicate: Name,
    /// Its arguments.
    pub args: Vec<Term>,
    /// The whole `( ... )`.
    pub span: Span,
}

/// `(function term ...)`: a numeric fluent.
#[derive(Debug, Clone, PartialEq)]
pub struct FluentRef {
    /// The function.
    pub function: Name,
    /// Its arguments.
    pub args: Vec<Term>,
    /// The whole `( ... )`.
    pub span: Span,
}

/// A numeric expression.
#[derive(Debug, Clone, PartialEq)]
pub struct NumExpr {
    /// What it is.
    pub kind: NumExprKind,
    /// Where it is written.
    pub span: Span,
}

/// Binary arithmetic operators.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum BinaryOp {
    Add,
    Sub,
    Mul,
    Div,
}

/// The kinds of numeric expression.
#[derive(Debug, Clone, PartialEq)]
pub enum NumExprKind {
    /// A literal number.
    Number(f64),
    /// The value of a fluent.
    Fluent(FluentRef),
    /// `?duration` (durative actions only).
    Duration,
    /// `total-time` (metrics only).
    TotalTime,
    /// `(op a b)`.
    Binary(BinaryOp, Box<NumExpr>, Box<NumExpr>),
    /// `(- a)`.
    Neg(Box<NumExpr>),
}

/// Numeric comparison operators.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum CompareOp {
    Lt,
    Le,
    Eq,
    Ge,
    Gt,
}

impl CompareOp {
    /// The PDDL symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            CompareOp::Lt => "<",
            CompareOp::Le => "<=",
            CompareOp::Eq => "=",
            CompareOp::Ge => ">=",
            CompareOp::Gt => ">",
        }
    }
}

/// When, relative to a durative action, a condition or effect applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TimeSpec {
    /// `at start`.
    AtStart,
    /// `at end`.
    AtEnd,
    /// `over all` (conditions only).
    OverAll,
}

impl fmt::Display for TimeSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            TimeSpec::AtStart => "at start",
            TimeSpec::AtEnd => "at end",
            TimeSpec::OverAll => "over all",
        })
    }
}

/// A condition (precondition, durative condition, goal).
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    /// What it is.
    pub kind: ConditionKind,
    /// Where it is written.
    pub span: Span,
}

/// The kinds of condition.
#[derive(Debug, Clone, PartialEq)]
pub enum ConditionKind {
    /// `(and ...)`; empty for `()`.
    And(Vec<Condition>),
    /// `(or ...)`.
    Or(Vec<Condition>),
    /// `(not c)`.
    Not(Box<Condition>),
    /// `(imply a b)`.
    Imply(Box<Condition>, Box<Condition>),
    /// `(exists (vars) c)`.
    Exists(Vec<TypedName>, Box<Condition>),
    /// `(forall (vars) c)`.
    Forall(Vec<TypedName>, Box<Condition>),
    /// `(p args)`.
    Atom(Atom),
    /// `(= a b)` between two terms.
    Equal(Term, Term),
    /// `(op a b)` between numeric expressions.
    Compare(CompareOp, NumExpr, NumExpr),
    /// `(at start c)`, `(at end c)`, `(over all c)`.
    Timed(TimeSpec, Box<Condition>),
}

/// Numeric update operators.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum AssignOp {
    Assign,
    Increase,
    Decrease,
    ScaleUp,
    ScaleDown,
}

impl AssignOp {
    /// The PDDL keyword.
    pub fn keyword(self) -> &'static str {
        match self {
            AssignOp::Assign => "assign",
            AssignOp::Increase => "increase",
            AssignOp::Decrease => "decrease",
            AssignOp::ScaleUp => "scale-up",
            AssignOp::ScaleDown => "scale-down",
        }
    }
}

/// An effect.
#[derive(Debug, Clone, PartialEq)]
pub struct Effect {
    /// What it is.
    pub kind: EffectKind,
    /// Where it is written.
    pub span: Span,
}

/// The kinds of effect.
#[derive(Debug, Clone, PartialEq)]
pub enum EffectKind {
    /// `(and ...)`; empty for `()`.
    And(Vec<Effect>),
    /// `(p args)`: make true.
    Add(Atom),
    /// `(not (p args))`: make false.
    Delete(Atom),
    /// `(forall (vars) e)`.
    Forall(Vec<TypedName>, Box<Effect>),
    /// `(when c e)`.
    When(Condition, Box<Effect>),
    /// `(op (f args) expr)`.
    Update(AssignOp, FluentRef, NumExpr),
    /// `(at start e)`, `(at end e)`.
    Timed(TimeSpec, Box<Effect>),
}

/// One conjunct of a `:duration` constraint: `(op ?duration value)`, possibly timed.
#[derive(Debug, Clone, PartialEq)]
pub struct DurationConstraint {
    /// `=`, `<=`, `>=` (and `<`, `>`, which VAL accepts).
    pub op: CompareOp,
    /// The right-hand side.
    pub value: NumExpr,
    /// `(at start ...)` / `(at end ...)` around it, if written.
    pub time: Option<TimeSpec>,
    /// The whole `( ... )`.
    pub span: Span,
}

/// The body of an action.
#[derive(Debug, Clone, PartialEq)]
pub enum ActionBody {
    /// `:action`.
    Instant {
        /// `:precondition`, if written.
        precondition: Option<Condition>,
        /// `:effect`, if written.
        effect: Option<Effect>,
    },
    /// `:durative-action`.
    Durative {
        /// `:duration` as a conjunction (empty for `()`).
        duration: Vec<DurationConstraint>,
        /// `:condition`, if written.
        condition: Option<Condition>,
        /// `:effect`, if written.
        effect: Option<Effect>,
    },
}

/// An action schema.
#[derive(Debug, Clone, PartialEq)]
pub struct Action {
    /// The action's name.
    pub name: Name,
    /// `:parameters`.
    pub parameters: Vec<TypedName>,
    /// Instantaneous or durative.
    pub body: ActionBody,
    /// The whole `(:action ...)`.
    pub span: Span,
}

impl Action {
    /// True for a `:durative-action`.
    pub fn is_durative(&self) -> bool {
        matches!(self.body, ActionBody::Durative { .. })
    }

    /// The precondition (instantaneous) or condition (durative), if any.
    pub fn condition(&self) -> Option<&Condition> {
        match &self.body {
            ActionBody::Instant { precondition, .. } => precondition.as_ref(),
            ActionBody::Durative { condition, .. } => condition.as_ref(),
        }
    }

    /// The effect, if any.
    pub fn effect(&self) -> Option<&Effect> {
        match &self.body {
            ActionBody::Instant { effect, .. } | ActionBody::Durative { effect, .. } => {
                effect.as_ref()
            }
        }
    }
}

/// A parsed domain.
#[derive(Debug, Clone)]
pub struct Domain {
    /// `(domain name)`.
    pub name: Name,
    /// `:requirements` as written (see [`RequirementKind::expansion`] for implications).
    pub requirements: Vec<Requirement>,
    /// `:types`: each type with its parent ([`TypeRef::Implicit`] = `object`).
    pub types: Vec<TypedName>,
    /// `:constants`.
    pub constants: Vec<TypedName>,
    /// `:predicates`.
    pub predicates: Vec<PredicateDecl>,
    /// `:functions`.
    pub functions: Vec<FunctionDecl>,
    /// `:action` and `:durative-action`, in file order.
    pub actions: Vec<Action>,
    /// The whole `(define ...)`.
    pub span: Span,
    /// The file it was read from.
    pub source: Arc<SourceFile>,
}

impl Domain {
    /// True if the domain declares `req` or a requirement that implies it.
    pub fn requires(&self, req: RequirementKind) -> bool {
        self.requirements
            .iter()
            .any(|r| r.kind.expansion().contains(&req))
    }

    /// The predicate declaration named `name` (lower case).
    pub fn predicate(&self, name: &str) -> Option<&PredicateDecl> {
        self.predicates.iter().find(|p| p.name.text == name)
    }

    /// The function declaration named `name` (lower case).
    pub fn function(&self, name: &str) -> Option<&FunctionDecl> {
        self.functions.iter().find(|f| f.name.text == name)
    }

    /// The action named `name` (lower case).
    pub fn action(&self, name: &str) -> Option<&Action> {
        self.actions.iter().find(|a| a.name.text == name)
    }

    /// The declared parents of type `ty` (lower case); `object` has none, an undeclared
    /// type has none, a type declared without a parent has `object`.
    pub fn parents_of(&self, ty: &str) -> Vec<&str> {
        let mut parents = Vec::new();
        for decl in self.types.iter().filter(|t| t.name.text == ty) {
            match &decl.ty {
                TypeRef::Implicit => parents.push("object"),
                other => parents.extend(other.names().iter().map(Name::as_str)),
            }
        }
        if parents.is_empty() && ty != "object" {
            parents.push("object");
        }
        parents
    }

    /// True if `sub` is `sup` or one of its descendants (every type is an `object`).
    /// Terminates on cyclic hierarchies (which the checker reports).
    pub fn is_subtype(&self, sub: &str, sup: &str) -> bool {
        let mut seen: Vec<&str> = Vec::new();
        let mut todo = vec![sub];
        while let Some(t) = todo.pop() {
            if t == sup || sup == "object" {
                return true;
            }
            if seen.contains(&t) {
                continue;
            }
            seen.push(t);
            todo.extend(self.parents_of(t));
        }
        false
    }

    /// True if a value declared of type `value` may fill a slot typed `slot`: some type of
    /// `value` is a subtype of some type of `slot` ([`TypeRef::Implicit`] is `object`).
    pub fn type_matches(&self, value: &TypeRef, slot: &TypeRef) -> bool {
        let object = ["object"];
        let values: Vec<&str> = match value {
            TypeRef::Implicit => object.to_vec(),
            other => other.names().iter().map(Name::as_str).collect(),
        };
        let slots: Vec<&str> = match slot {
            TypeRef::Implicit => object.to_vec(),
            other => other.names().iter().map(Name::as_str).collect(),
        };
        values
            .iter()
            .all(|v| slots.iter().any(|s| self.is_subtype(v, s)))
    }
}

/// One `:init` entry.
#[derive(Debug, Clone, PartialEq)]
pub struct InitElement {
    /// What it is.
    pub kind: InitKind,
    /// The whole `( ... )`.
    pub span: Span,
}

/// The kinds of `:init` entry.
#[derive(Debug, Clone, PartialEq)]
pub enum InitKind {
    /// `(p objects)`: true initially.
    Fact(Atom),
    /// `(= (f objects) value)`.
    Value(FluentRef, f64),
    /// `(at time (p objects))` (`positive`) or `(at time (not (p objects)))`.
    Timed {
        /// When it happens.
        time: f64,
        /// The fact.
        atom: Atom,
        /// Made true (`true`) or false.
        positive: bool,
    },
}

/// `minimize` or `maximize`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Optimization {
    /// `minimize`.
    Minimize,
    /// `maximize`.
    Maximize,
}

/// `(:metric minimize expr)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Metric {
    /// Direction.
    pub optimization: Optimization,
    /// What is optimised ([`NumExprKind::TotalTime`] for `total-time`).
    pub expr: NumExpr,
    /// The whole `(:metric ...)`.
    pub span: Span,
}

/// A parsed problem.
#[derive(Debug, Clone)]
pub struct Problem {
    /// `(problem name)`.
    pub name: Name,
    /// `(:domain name)`.
    pub domain_name: Name,
    /// `:requirements` of the problem, if any.
    pub requirements: Vec<Requirement>,
    /// `:objects`.
    pub objects: Vec<TypedName>,
    /// `:init`.
    pub init: Vec<InitElement>,
    /// `:goal` (a problem without one is refused by the parser).
    pub goal: Condition,
    /// `:metric`, if any.
    pub metric: Option<Metric>,
    /// The whole `(define ...)`.
    pub span: Span,
    /// The file it was read from.
    pub source: Arc<SourceFile>,
}
