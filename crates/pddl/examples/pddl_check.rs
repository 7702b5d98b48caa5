//! Parse and check a domain (and optionally a problem), print the diagnostics, and report
//! how long it took: `cargo run --release -p tmpnav-pddl --example pddl_check -- D [P]`.
//! `cargo xtask bench-pddl` runs it on a generated 1 MB problem.

use std::time::Instant;

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(domain_path) = args.first() else {
        eprintln!("usage: pddl_check DOMAIN [PROBLEM]");
        return std::process::ExitCode::from(2);
    };
    let read = |path: &str| match std::fs::read_to_string(path) {
        Ok(text) => Some(text),
        Err(err) => {
            eprintln!("error: cannot read {path}: {err}");
            None
        }
    };
    let Some(domain_text) = read(domain_path) else {
        return std::process::ExitCode::from(1);
    };
    let problem = match args.get(1) {
        Some(path) => match read(path) {
            Some(text) => Some((path.clone(), text)),
            None => return std::process::ExitCode::from(1),
        },
        None => None,
    };
    // Repeat the timed part: the machine may be busy, the minimum is the honest figure.
    let repeats: usize = std::env::var("PDDL_CHECK_REPEATS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    let mut best = f64::INFINITY;
    for _ in 1..repeats {
        let t0 = Instant::now();
        if let Ok(d) = tmpnav_pddl::parse_domain(&domain_text, domain_path) {
            let _ = tmpnav_pddl::check_domain(&d);
            if let Some((path, text)) = &problem
                && let Ok(p) = tmpnav_pddl::parse_problem(text, path)
            {
                let _ = tmpnav_pddl::check_problem(&d, &p);
            }
        }
        best = best.min(t0.elapsed().as_secs_f64());
    }
    let started = Instant::now();
    let domain = match tmpnav_pddl::parse_domain(&domain_text, domain_path) {
        Ok(d) => d,
        Err(diags) => {
            eprint!("{}", diags.render());
            return std::process::ExitCode::from(1);
        }
    };
    let mut diags = tmpnav_pddl::check_domain(&domain);
    let parsed_domain = started.elapsed();
    let mut bytes = domain_text.len();
    let mut problem_times = None;
    if let Some((path, text)) = &problem {
        bytes += text.len();
        let t0 = Instant::now();
        match tmpnav_pddl::parse_problem(text, path) {
            Ok(p) => {
                let parsed = t0.elapsed();
                diags.extend(tmpnav_pddl::check_problem(&domain, &p));
                problem_times = Some((parsed, t0.elapsed() - parsed, p.init.len()));
            }
            Err(d) => diags.extend(d),
        }
    }
    let total = started.elapsed();
    eprint!("{}", diags.render());
    println!(
        "domain: parse+check {:.3} ms",
        parsed_domain.as_secs_f64() * 1e3
    );
    if let Some((parse, check, init)) = problem_times {
        println!(
            "problem: parse {:.3} ms, check {:.3} ms ({init} init entries)",
            parse.as_secs_f64() * 1e3,
            check.as_secs_f64() * 1e3
        );
    }
    let best = best.min(total.as_secs_f64());
    println!(
        "total: {:.3} ms for {:.2} MB (best of {repeats}: {:.3} ms, {:.1} MB/s)",
        total.as_secs_f64() * 1e3,
        bytes as f64 / 1e6,
        best * 1e3,
        bytes as f64 / 1e6 / best
    );
    if diags.has_errors() {
        std::process::ExitCode::from(1)
    } else {
        std::process::ExitCode::SUCCESS
    }
}
