//! Binding an attachment to a domain: the fluent names a plugin declares must be the
//! domain's, or the plugin would silently never be called (a misnamed indirect fluent)
//! or be called without its `from`/`to` (a misnamed trigger fluent).
//!
//! Checked before grounding, against the lifted domain:
//! - every indirect fluent (`external`, `bound`) is a function the domain declares with no
//!   parameters (the attachment writes one value per call);
//! - the trigger fluent (`triggered`) is a function the domain declares and some action
//!   updates (its `increase` names the motion asked for).
//!
//! A refusal names the plugin's fluent and the domain's candidates: the functions without
//! parameters that no action updates (what an indirect fluent looks like), or the functions
//! that some action updates (what a trigger looks like). The planner reads the domain's
//! names lower-cased, so a plugin must declare them in lower case (`External` is refused,
//! with `external` among the candidates).

use crate::ground::GroundError;
use std::collections::BTreeSet;
use tmpnav_pddl as pddl;

fn updated_functions(effect: &pddl::Effect, out: &mut BTreeSet<String>) {
    match &effect.kind {
        pddl::EffectKind::And(parts) => parts.iter().for_each(|p| updated_functions(p, out)),
        pddl::EffectKind::Forall(_, e)
        | pddl::EffectKind::When(_, e)
        | pddl::EffectKind::Timed(_, e) => updated_functions(e, out),
        pddl::EffectKind::Update(_, f, _) => {
            out.insert(f.function.text.clone());
        }
        pddl::EffectKind::Add(_) | pddl::EffectKind::Delete(_) => {}
    }
}

fn num_reads(e: &pddl::NumExpr, out: &mut BTreeSet<String>) {
    match &e.kind {
        pddl::NumExprKind::Fluent(f) => {
            out.insert(f.function.text.clone());
        }
        pddl::NumExprKind::Binary(_, a, b) => {
            num_reads(a, out);
            num_reads(b, out);
        }
        pddl::NumExprKind::Neg(a) => num_reads(a, out),
        _ => {}
    }
}

fn effect_reads(effect: &pddl::Effect, out: &mut BTreeSet<String>) {
    match &effect.kind {
        pddl::EffectKind::And(parts) => parts.iter().for_each(|p| effect_reads(p, out)),
        pddl::EffectKind::Forall(_, e)
        | pddl::EffectKind::When(_, e)
        | pddl::EffectKind::Timed(_, e) => effect_reads(e, out),
        pddl::EffectKind::Update(_, _, value) => num_reads(value, out),
        pddl::EffectKind::Add(_) | pddl::EffectKind::Delete(_) => {}
    }
}

/// The functions of `domain` that look written by an attachment: without parameters,
/// updated by no action, and read by some action's effect (`(increase (act-cost)
/// (external))`). Without the attachment their values are only what `:init` says, so a
/// metric computed from them is not the plan's real cost.
pub fn indirect_candidates(domain: &pddl::Domain) -> Vec<String> {
    let (mut updated, mut read) = (BTreeSet::new(), BTreeSet::new());
    for action in &domain.actions {
        if let Some(effect) = action.effect() {
            updated_functions(effect, &mut updated);
            effect_reads(effect, &mut read);
        }
    }
    domain
        .functions
        .iter()
        .filter(|f| {
            f.parameters.is_empty()
                && !updated.contains(&f.name.text)
                && read.contains(&f.name.text)
        })
        .map(|f| f.name.text.clone())
        .collect()
}

fn quoted(names: &[&str]) -> String {
    if names.is_empty() {
        return "none".to_owned();
    }
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Checks the names `attachment` declares against `domain` (see the module docs).
pub fn check_attachment_fluents(
    domain: &pddl::Domain,
    attachment: &str,
    indirect: &[String],
    trigger: &str,
) -> Result<(), GroundError> {
    let mut updated = BTreeSet::new();
    for action in &domain.actions {
        if let Some(effect) = action.effect() {
            updated_functions(effect, &mut updated);
        }
    }
    let declared = |name: &str| domain.functions.iter().find(|f| f.name.text == name);
    let location = {
        let lc = domain.source.line_column(domain.name.span.start);
        format!("{}:{}:{}", domain.source.name(), lc.line, lc.column)
    };
    let refuse = |message: String| GroundError {
        location: location.clone(),
        message,
    };
    for name in indirect {
        if declared(name).is_some_and(|f| f.parameters.is_empty()) {
            continue;
        }
        let candidates: Vec<&str> = domain
            .functions
            .iter()
            .filter(|f| f.parameters.is_empty() && !updated.contains(&f.name.text))
            .map(|f| f.name.text.as_str())
            .collect();
        let what = if declared(name).is_some() {
            "declares with parameters"
        } else {
            "does not declare"
        };
        return Err(refuse(format!(
            "the plugin `{attachment}` writes the indirect fluent `{name}`, which the domain \
             {what}; an indirect fluent must be a function without parameters. Candidates \
             in the domain (functions without parameters that no action updates): {}",
            quoted(&candidates)
        )));
    }
    let trigger_ok = declared(trigger).is_some_and(|f| updated.contains(&f.name.text));
    if !trigger_ok {
        let candidates: Vec<&str> = domain
            .functions
            .iter()
            .filter(|f| updated.contains(&f.name.text))
            .map(|f| f.name.text.as_str())
            .collect();
        let what = if declared(trigger).is_some() {
            "declares but no action updates"
        } else {
            "does not declare"
        };
        return Err(refuse(format!(
            "the plugin `{attachment}` is triggered by the fluent `{trigger}`, which the \
             domain {what}; the trigger must be a function that the navigation actions \
             increase, e.g. `(increase (triggered ?from ?to) 1)`. Candidates in the domain \
             (functions some action updates): {}",
            quoted(&candidates)
        )));
    }
    Ok(())
}
