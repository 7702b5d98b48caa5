//! Plan files: the IPC temporal format (`0.000: (goto_region r s c4) [100.000]`, as VAL
//! reads it) and the sequential format (`(a b c)` per line, `; cost = N` comments).

use crate::ast::Name;
use crate::diagnostic::{Diagnostic, Diagnostics};
use crate::parse::parse_number;
use crate::source::{SourceFile, Span};
use std::fmt::Write as _;
use std::sync::Arc;

/// One step of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanStep {
    /// Start time (temporal plans); `None` in a sequential plan.
    pub time: Option<f64>,
    /// The action's name.
    pub action: Name,
    /// Its arguments (object names).
    pub args: Vec<Name>,
    /// Duration in `[...]` (temporal plans; `None` for an instantaneous step).
    pub duration: Option<f64>,
    /// The step's text on its line.
    pub span: Span,
}

/// Which format a plan is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanFormat {
    /// `time: (action args) [duration]`.
    Temporal,
    /// `(action args)`.
    Sequential,
}

/// A plan read from or written to a file.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The steps in file order.
    pub steps: Vec<PlanStep>,
    /// `; cost = N` if the file states it (the last such comment wins).
    pub cost: Option<f64>,
    /// Temporal or sequential (a file without steps is sequential).
    pub format: PlanFormat,
}

impl Plan {
    /// Render in the IPC temporal format: `0.000: (a b) [1.000]`, one step per line,
    /// three decimals as VAL expects; steps without a time are placed one after the other
    /// (each starting when the previous one ends, plus 0.001), steps without a duration
    /// are written without `[...]`.
    pub fn to_temporal(&self) -> String {
        let mut out = String::new();
        if let Some(cost) = self.cost {
            let _ = writeln!(out, "; cost = {cost}");
        }
        let mut clock = 0.0_f64;
        for step in &self.steps {
            let time = step.time.unwrap_or(clock);
            let _ = write!(out, "{time:.3}: {}", step_text(step));
            if let Some(d) = step.duration {
                let _ = write!(out, " [{d:.3}]");
            }
            out.push('\n');
            clock = time + step.duration.unwrap_or(0.0) + 0.001;
        }
        out
    }

    /// Render in the sequential format: `(a b)` per line, then `; cost = N` if known.
    pub fn to_sequential(&self) -> String {
        let mut out = String::new();
        for step in &self.steps {
            out.push_str(&step_text(step));
            out.push('\n');
        }
        if let Some(cost) = self.cost {
            let _ = writeln!(out, "; cost = {cost}");
        }
        out
    }
}

fn step_text(step: &PlanStep) -> String {
    let mut s = format!("({}", step.action.original);
    for a in &step.args {
        s.push(' ');
        s.push_str(&a.original);
    }
    s.push(')');
    s
}

/// Read a plan file in either format (decided by its first step). `file` is the name used
/// in diagnostics.
pub fn parse_plan(source: &str, file: &str) -> Result<Plan, Diagnostics> {
    parse_plan_file(&SourceFile::new(file, source))
}

/// [`parse_plan`] on an already wrapped file: keep the `Arc` to report problems found
/// later (by a validator) at the steps' spans.
pub fn parse_plan_file(file: &Arc<SourceFile>) -> Result<Plan, Diagnostics> {
    let source = file.text();
    let mut diags = Diagnostics::new();
    let mut steps = Vec::new();
    let mut cost = None;
    let mut format: Option<(PlanFormat, Span)> = None;
    let mut offset = 0;
    for raw_line in source.split_inclusive('\n') {
        let line_start = offset;
        offset += raw_line.len();
        let line = raw_line.trim_end_matches(['\n', '\r']);
        let (code, comment) = match line.find(';') {
            Some(i) => (&line[..i], Some((i, &line[i + 1..]))),
            None => (line, None),
        };
        if let Some((at, text)) = comment
            && let Some(value) = cost_comment(text)
        {
            match value {
                Ok(v) => cost = Some(v),
                Err(bad) => diags.push(Diagnostic::error(
                    file,
                    Span::new(line_start + at, line_start + line.len()),
                    format!("`{bad}` is not a number: expected `; cost = NUMBER`"),
                )),
            }
        }
        if code.trim().is_empty() {
            continue;
        }
        match step(file, code, line_start) {
            Ok(step) => {
                let this = if step.time.is_some() {
                    PlanFormat::Temporal
                } else {
                    PlanFormat::Sequential
                };
                match format {
                    None => format = Some((this, step.span)),
                    Some((first, first_span)) if first != this => {
                        let (want, got) = match first {
                            PlanFormat::Temporal => {
                                ("timed (`0.000: (a b) [1.000]`)", "has no start time")
                            }
                            PlanFormat::Sequential => ("untimed (`(a b)`)", "has a start time"),
                        };
                        diags.push(
                            Diagnostic::error(
                                file,
                                step.span,
                                format!("this step {got}, but the plan's first step is {want}: a plan is either temporal or sequential"),
                            )
                            .with_label(file, first_span, "the first step"),
                        );
                    }
                    Some(_) => {}
                }
                steps.push(step);
            }
            Err(d) => diags.push(*d),
        }
    }
    if diags.has_errors() {
        return Err(diags);
    }
    Ok(Plan {
        steps,
        cost,
        format: format.map_or(PlanFormat::Sequential, |(f, _)| f),
    })
}

/// `cost = N` (after the `;`); `Some(Err(text))` when N is not a number.
fn cost_comment(text: &str) -> Option<Result<f64, String>> {
    let rest = text
        .trim_start()
        .strip_prefix("cost")?
        .trim_start()
        .strip_prefix('=')?;
    let value = rest.split_whitespace().next().unwrap_or("");
    Some(parse_number(value).ok_or_else(|| value.to_owned()))
}

fn step(
    file: &Arc<SourceFile>,
    code: &str,
    line_start: usize,
) -> Result<PlanStep, Box<Diagnostic>> {
    let at = |i: usize, j: usize| Span::new(line_start + i, line_start + j);
    let first = code.len() - code.trim_start().len();
    let open = code.find('(').ok_or_else(|| {
        Box::new(Diagnostic::error(
            file,
            at(first, code.trim_end().len()),
            "expected a plan step such as `(action arg ...)` or `0.000: (action arg ...) [1.000]`",
        ))
    })?;
    let time = if code[..open].trim().is_empty() {
        None
    } else {
        let prefix = code[..open].trim_end();
        let Some(number) = prefix.trim_start().strip_suffix(':') else {
            return Err(Box::new(Diagnostic::error(
                file,
                at(first, open),
                format!(
                    "expected `TIME:` before the step, found `{}`",
                    prefix.trim_start()
                ),
            )));
        };
        let number = number.trim();
        match parse_number(number) {
            Some(t) if t >= 0.0 => Some(t),
            Some(_) => {
                return Err(Box::new(Diagnostic::error(
                    file,
                    at(first, first + number.len()),
                    "a step cannot start before time 0",
                )));
            }
            None => {
                return Err(Box::new(Diagnostic::error(
                    file,
                    at(first, first + number.len()),
                    format!("`{number}` is not a start time: expected a number such as `0.000`"),
                )));
            }
        }
    };
    let close = code[open..].find(')').map(|i| open + i).ok_or_else(|| {
        Box::new(Diagnostic::error(
            file,
            at(open, open + 1),
            "unclosed parenthesis: this step's `(` is never closed on its line",
        ))
    })?;
    let inner = &code[open + 1..close];
    if let Some(nested) = inner.find('(') {
        return Err(Box::new(Diagnostic::error(
            file,
            at(open + 1 + nested, open + 2 + nested),
            "a plan step is `(action object ...)`: arguments cannot be lists",
        )));
    }
    let mut words = Vec::new();
    let mut pos = 0;
    for word in inner.split_whitespace() {
        let i = pos + inner[pos..].find(word).unwrap_or(0);
        pos = i + word.len();
        words.push(Name::new(word, at(open + 1 + i, open + 1 + pos)));
    }
    let mut words = words.into_iter();
    let Some(action) = words.next() else {
        return Err(Box::new(Diagnostic::error(
            file,
            at(open, close + 1),
            "a plan step needs an action name: `(action object ...)`",
        )));
    };
    let args: Vec<Name> = words.collect();
    let rest = &code[close + 1..];
    let rest_start = close + 1 + (rest.len() - rest.trim_start().len());
    let rest = rest.trim();
    let mut end = close + 1;
    let duration = if rest.is_empty() {
        None
    } else if let Some(body) = rest.strip_prefix('[').and_then(|r| r.strip_suffix(']')) {
        end = rest_start + rest.len();
        match parse_number(body.trim()) {
            Some(d) if d >= 0.0 => Some(d),
            _ => {
                return Err(Box::new(Diagnostic::error(
                    file,
                    at(rest_start, end),
                    format!(
                        "`{}` is not a duration: expected `[NUMBER]` with a non-negative number",
                        body.trim()
                    ),
                )));
            }
        }
    } else {
        return Err(Box::new(Diagnostic::error(
            file,
            at(rest_start, rest_start + rest.len()),
            format!("unexpected `{rest}` after the step: expected nothing or a duration `[1.000]`"),
        )));
    };
    if time.is_none() && duration.is_some() {
        return Err(Box::new(Diagnostic::error(
            file,
            at(rest_start, end),
            "a duration `[...]` needs a start time: write `0.000: (action ...) [duration]`",
        )));
    }
    Ok(PlanStep {
        time,
        action,
        args,
        duration,
        span: at(first, end),
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn temporal_round_trip() {
        let text = "; cost = 57.01\n0.000: (goto_region r s c4) [100.000]\n100.001: (collect_document r c4) [20.000]\n";
        let plan = parse_plan(text, "p.plan").unwrap();
        assert_eq!(plan.format, PlanFormat::Temporal);
        assert_eq!(plan.cost, Some(57.01));
        assert_eq!(plan.steps.len(), 2);
        assert_eq!(plan.steps[0].action.as_str(), "goto_region");
        let args: Vec<&str> = plan.steps[0].args.iter().map(Name::as_str).collect();
        assert_eq!(args, ["r", "s", "c4"]);
        assert_eq!(plan.steps[1].time, Some(100.001));
        assert_eq!(plan.steps[1].duration, Some(20.0));
        assert_eq!(plan.to_temporal(), text);
        assert_eq!(parse_plan(&plan.to_temporal(), "again").unwrap(), plan);
    }

    #[test]
    fn sequential_round_trip_and_cost() {
        let text = "(pick-up a)\n(stack a b) ; comment\n; cost = 2 (unit cost)\n";
        let plan = parse_plan(text, "p.plan").unwrap();
        assert_eq!(plan.format, PlanFormat::Sequential);
        assert_eq!(plan.cost, Some(2.0));
        assert_eq!(
            plan.to_sequential(),
            "(pick-up a)\n(stack a b)\n; cost = 2\n"
        );
        // Sequential steps scheduled one after another, epsilon apart.
        let timed = Plan {
            steps: plan
                .steps
                .iter()
                .map(|s| PlanStep {
                    duration: Some(1.0),
                    ..s.clone()
                })
                .collect(),
            ..plan.clone()
        };
        assert_eq!(
            timed.to_temporal(),
            "; cost = 2\n0.000: (pick-up a) [1.000]\n1.001: (stack a b) [1.000]\n"
        );
    }

    fn first_error(text: &str) -> (usize, usize, String) {
        let err = parse_plan(text, "p.plan").unwrap_err();
        let r = &err.records()[0];
        (r.line, r.column, r.message.clone())
    }

    #[test]
    fn errors_point_at_the_token() {
        assert_eq!(
            first_error("0.000: (a b) [1]\nx.5: (c) [2]\n"),
            (
                2,
                1,
                "`x.5` is not a start time: expected a number such as `0.000`".to_owned()
            )
        );
        assert_eq!(
            first_error("  (a b\n"),
            (
                1,
                3,
                "unclosed parenthesis: this step's `(` is never closed on its line".to_owned()
            )
        );
        assert_eq!(
            first_error("0.0: (a) [-1]\n"),
            (
                1,
                10,
                "`-1` is not a duration: expected `[NUMBER]` with a non-negative number".to_owned()
            )
        );
        assert_eq!(
            first_error("(a)\n1.0: (b) [2]\n"),
            (2, 1, "this step has a start time, but the plan's first step is untimed (`(a b)`): a plan is either temporal or sequential".to_owned())
        );
        assert_eq!(
            first_error("(a) junk\n"),
            (
                1,
                5,
                "unexpected `junk` after the step: expected nothing or a duration `[1.000]`"
                    .to_owned()
            )
        );
        assert_eq!(
            first_error("(a)\n; cost = lots\n"),
            (
                2,
                1,
                "`lots` is not a number: expected `; cost = NUMBER`".to_owned()
            )
        );
        assert_eq!(
            first_error("hello\n"),
            (1, 1, "expected a plan step such as `(action arg ...)` or `0.000: (action arg ...) [1.000]`".to_owned())
        );
    }

    #[test]
    fn empty_plan_is_sequential_and_empty() {
        let plan = parse_plan("; nothing to do\n\n", "p").unwrap();
        assert!(plan.steps.is_empty());
        assert_eq!(plan.format, PlanFormat::Sequential);
    }
}
