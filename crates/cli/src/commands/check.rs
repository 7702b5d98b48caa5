//! `tmpnav check`: parse and check a domain and optionally a problem; print a summary (or
//! JSON with `--json`), or the diagnostics. Warnings are printed but do not fail.

use crate::exit::Outcome;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use tmpnav_pddl::{
    ActionBody, Diagnostics, Domain, FunctionType, InitKind, Optimization, Problem, SourceFile,
    TypeRef,
};

/// Arguments of `tmpnav check`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The PDDL domain file.
    #[arg(long)]
    pub domain: PathBuf,
    /// A PDDL problem file for the domain.
    #[arg(long)]
    pub problem: Option<PathBuf>,
    /// Print the summary (or the diagnostics) as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

fn read(path: &Path) -> Result<std::sync::Arc<SourceFile>, String> {
    std::fs::read_to_string(path)
        .map(|text| SourceFile::new(path.display().to_string(), text))
        .map_err(|e| format!("cannot read {}: {e}", path.display()))
}

/// Run `tmpnav check`.
pub fn run(args: Args) -> Outcome {
    let mut diags = Diagnostics::new();
    let domain_file = match read(&args.domain) {
        Ok(f) => f,
        Err(message) => return io_failure(&message, args.json),
    };
    let problem_file = match args.problem.as_deref().map(read).transpose() {
        Ok(f) => f,
        Err(message) => return io_failure(&message, args.json),
    };
    let domain = match tmpnav_pddl::parse_domain_file(&domain_file) {
        Ok(d) => {
            diags.extend(tmpnav_pddl::check_domain(&d));
            Some(d)
        }
        Err(d) => {
            diags.extend(d);
            None
        }
    };
    let problem = match (&domain, &problem_file) {
        (Some(domain), Some(file)) => match tmpnav_pddl::parse_problem_file(file) {
            Ok(p) => {
                diags.extend(tmpnav_pddl::check_problem(domain, &p));
                Some(p)
            }
            Err(d) => {
                diags.extend(d);
                None
            }
        },
        (None, Some(file)) => {
            // Still report the problem's own syntax errors, so one run shows them all.
            if let Err(d) = tmpnav_pddl::parse_problem_file(file) {
                diags.extend(d);
            }
            None
        }
        _ => None,
    };
    let ok = !diags.has_errors();
    if args.json {
        let mut out = json!({
            "ok": ok,
            "diagnostics": serde_json::to_value(diags.records()).unwrap_or(Value::Null),
        });
        if ok && let Some(domain) = &domain {
            out["domain"] = domain_json(domain);
            if let Some(problem) = &problem {
                out["problem"] = problem_json(problem);
            }
        }
        println!("{}", serde_json::to_string_pretty(&out).unwrap_or_default());
    } else {
        // Colour only for a person at a terminal (and never when NO_COLOR is set).
        let color = std::io::IsTerminal::is_terminal(&std::io::stderr())
            && std::env::var_os("NO_COLOR").is_none();
        eprint!(
            "{}",
            if color {
                diags.render_ansi()
            } else {
                diags.render()
            }
        );
        if ok && let Some(domain) = &domain {
            print!("{}", domain_summary(domain));
            if let Some(problem) = &problem {
                print!("{}", problem_summary(problem));
            }
        }
        let errors = diags.errors().count();
        let warnings = diags.len() - errors;
        if ok {
            println!("ok: no errors, {warnings} warning{}", plural(warnings));
        } else {
            eprintln!(
                "{errors} error{}, {warnings} warning{}",
                plural(errors),
                plural(warnings)
            );
        }
    }
    if ok {
        Outcome::Success
    } else {
        Outcome::InvalidInput
    }
}

fn io_failure(message: &str, json: bool) -> Outcome {
    if json {
        println!(
            "{}",
            json!({"ok": false, "diagnostics": [], "error": message})
        );
    } else {
        eprintln!("error: {message}");
    }
    Outcome::InvalidInput
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

fn source_text(file: &SourceFile, span: tmpnav_pddl::Span) -> String {
    file.slice(span)
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

fn shorten(text: String, max: usize) -> String {
    if text.chars().count() <= max {
        return text;
    }
    let cut: String = text.chars().take(max).collect();
    format!("{cut} ...")
}

fn domain_summary(domain: &Domain) -> String {
    let mut s = format!("domain {} ({})\n", domain.name, domain.source.name());
    let reqs: Vec<&str> = domain
        .requirements
        .iter()
        .map(|r| r.kind.keyword())
        .collect();
    s += &format!(
        "  requirements  {}\n",
        if reqs.is_empty() {
            "(none: :strips)".to_owned()
        } else {
            reqs.join(" ")
        }
    );
    let types: Vec<String> = domain
        .types
        .iter()
        .map(|t| match &t.ty {
            TypeRef::Implicit => t.name.to_string(),
            parent => format!("{} - {parent}", t.name),
        })
        .collect();
    s += &format!("  types         {}  {}\n", types.len(), types.join(", "));
    let preds: Vec<String> = domain
        .predicates
        .iter()
        .map(|p| format!("{}/{}", p.name, p.parameters.len()))
        .collect();
    s += &format!("  predicates    {}  {}\n", preds.len(), preds.join(", "));
    let funcs: Vec<String> = domain
        .functions
        .iter()
        .map(|f| format!("{}/{}", f.name, f.parameters.len()))
        .collect();
    s += &format!("  functions     {}  {}\n", funcs.len(), funcs.join(", "));
    let durative = domain.actions.iter().filter(|a| a.is_durative()).count();
    s += &format!(
        "  actions       {} ({durative} durative)\n",
        domain.actions.len()
    );
    for a in &domain.actions {
        let params: Vec<String> = a
            .parameters
            .iter()
            .map(|p| format!("{} - {}", p.name, p.ty))
            .collect();
        let kind = if a.is_durative() {
            "durative"
        } else {
            "instant"
        };
        s += &format!(
            "    {:<20} {kind:<8} ({})\n",
            a.name.to_string(),
            params.join(" ")
        );
    }
    s
}

fn init_counts(problem: &Problem) -> (usize, usize, usize) {
    let mut counts = (0, 0, 0);
    for item in &problem.init {
        match item.kind {
            InitKind::Fact(_) => counts.0 += 1,
            InitKind::Value(..) => counts.1 += 1,
            InitKind::Timed { .. } => counts.2 += 1,
        }
    }
    counts
}

fn objects_by_type(problem: &Problem) -> BTreeMap<String, usize> {
    let mut by_type = BTreeMap::new();
    for o in &problem.objects {
        *by_type.entry(o.ty.to_string()).or_insert(0) += 1;
    }
    by_type
}

fn metric_text(problem: &Problem) -> Option<String> {
    problem.metric.as_ref().map(|m| {
        let direction = match m.optimization {
            Optimization::Minimize => "minimize",
            Optimization::Maximize => "maximize",
        };
        format!("{direction} {}", source_text(&problem.source, m.expr.span))
    })
}

fn problem_summary(problem: &Problem) -> String {
    let mut s = format!("problem {} ({})\n", problem.name, problem.source.name());
    let by_type: Vec<String> = objects_by_type(problem)
        .iter()
        .map(|(t, n)| format!("{n} {t}"))
        .collect();
    s += &format!(
        "  objects       {}  ({})\n",
        problem.objects.len(),
        by_type.join(", ")
    );
    let (facts, values, timed) = init_counts(problem);
    s += &format!(
        "  init          {}  ({facts} fact{}, {values} fluent value{}, {timed} timed literal{})\n",
        problem.init.len(),
        plural(facts),
        plural(values),
        plural(timed)
    );
    s += &format!(
        "  goal          {}\n",
        shorten(source_text(&problem.source, problem.goal.span), 100)
    );
    s += &format!(
        "  metric        {}\n",
        metric_text(problem).unwrap_or_else(|| "(none)".to_owned())
    );
    s
}

fn domain_json(domain: &Domain) -> Value {
    json!({
        "file": domain.source.name(),
        "name": domain.name.as_str(),
        "requirements": domain.requirements.iter().map(|r| r.kind.keyword()).collect::<Vec<_>>(),
        "types": domain.types.iter().map(|t| json!({
            "name": t.name.as_str(),
            "parents": match &t.ty {
                TypeRef::Implicit => vec!["object".to_owned()],
                other => other.names().iter().map(|n| n.text.clone()).collect(),
            },
        })).collect::<Vec<_>>(),
        "predicates": domain.predicates.iter().map(|p| json!({
            "name": p.name.as_str(),
            "parameters": p.parameters.iter().map(|x| json!({"name": x.name.as_str(), "type": x.ty.to_string()})).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "functions": domain.functions.iter().map(|f| json!({
            "name": f.name.as_str(),
            "parameters": f.parameters.iter().map(|x| json!({"name": x.name.as_str(), "type": x.ty.to_string()})).collect::<Vec<_>>(),
            "type": match &f.ty { FunctionType::Number => "number".to_owned(), FunctionType::Object(t) => t.to_string() },
        })).collect::<Vec<_>>(),
        "actions": domain.actions.iter().map(|a| json!({
            "name": a.name.as_str(),
            "durative": matches!(a.body, ActionBody::Durative { .. }),
            "parameters": a.parameters.iter().map(|x| json!({"name": x.name.as_str(), "type": x.ty.to_string()})).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    })
}

fn problem_json(problem: &Problem) -> Value {
    let (facts, values, timed) = init_counts(problem);
    json!({
        "file": problem.source.name(),
        "name": problem.name.as_str(),
        "domain": problem.domain_name.as_str(),
        "objects": problem.objects.len(),
        "objects_by_type": objects_by_type(problem),
        "init": problem.init.len(),
        "init_facts": facts,
        "init_values": values,
        "init_timed_literals": timed,
        "goal": source_text(&problem.source, problem.goal.span),
        "metric": metric_text(problem),
    })
}
