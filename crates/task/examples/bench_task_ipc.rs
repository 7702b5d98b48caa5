//! Benchmark of the task planner on the IPC-2002 instances the repository ships (run by
//! `cargo xtask bench-task`): every instance of `crates/pddl/tests/corpus/ipc-2002`, with
//! A* (LM-cut), greedy best-first search (h_FF, or h_FF over costs plus one, with
//! preferred operators, or LAMA's alternation of h_FF plus one with the landmark count)
//! and its lazy variant (deferred evaluation, boosted preferred
//! operators), a time limit per
//! instance and search. For each: solved or not, wall time (grounding and search) and wall
//! time to the first plan (less when the search goes on for a shorter schedule), nodes
//! expanded, the scheduled plan's cost and makespan (and the sequential makespan), and
//! VAL's verdict on the scheduled plan (`Validate -t 0.001`) when VAL is installed; beside
//! them, LPG-td's first plan (`lpg -n 1`) as measured for this repository
//! (`lpg_td_ipc_2002.tsv`, how: `measure_lpg_td.sh`).
//!
//! Usage: `bench_task_ipc [--time-limit SECS] [--max-nodes N] [--domain SUBSTRING] [--instance NAME]
//! [--search astar|gbfs|lazy-gbfs] [--gbfs-heuristic ff|ff-plus-one|lama] [--no-exploration] [--plans DIR]`
//! (default: 10 s, every domain, all three searches, the greedy ones with LAMA's
//! alternation and type-based exploration; `--gbfs-heuristic ff` was the default before
//! LAMA's, `--no-exploration` turns the exploration off, for comparison; `--instance`
//! keeps the instances whose file stem is `NAME`, e.g. `instance-6`, for profiling one;
//! `--max-nodes` limits the expansions too: with a generous time limit the runs then do
//! not depend on the machine's speed, to check that a change leaves the search's
//! decisions alone; `--plans DIR` writes each plan found, as found and as scheduled, to
//! `DIR/<domain>-<instance>-<search>.plan`, to compare two builds' plans with `diff -r`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};
use tmpnav_task::heuristic::HeuristicKind;
use tmpnav_task::plan_output::format_plan;
use tmpnav_task::search::{Limits, Options, Outcome, SearchKind};

/// LPG-td's figures, measured (see `measure_lpg_td.sh`).
const LPG_TD: &str = include_str!("lpg_td_ipc_2002.tsv");

/// One LPG-td row: wall time, makespan, metric.
struct Lpg {
    wall: f64,
    makespan: f64,
    metric: f64,
}

fn lpg_figures() -> Vec<((String, String), Option<Lpg>)> {
    LPG_TD
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .filter_map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            let key = (f.first()?.to_string(), f.get(1)?.to_string());
            let solved = *f.get(2)? == "yes" && *f.get(6)? == "valid";
            let row = solved
                .then(|| {
                    Some(Lpg {
                        wall: f.get(3)?.parse().ok()?,
                        makespan: f.get(4)?.parse().ok()?,
                        metric: f.get(5)?.parse().ok()?,
                    })
                })
                .flatten();
            Some((key, row))
        })
        .collect()
}

/// One run's result.
struct Row {
    solved: bool,
    wall: f64,
    /// Wall time to the first plan (less than `wall` when the search went on after it
    /// for a shorter schedule).
    first: f64,
    expanded: u64,
    cost: Option<f64>,
    makespan: Option<f64>,
    sequential_makespan: Option<f64>,
    val: &'static str,
}

/// Per search: runs, solved, VAL-valid, times (unsolved: infinite), and the makespan ratios
/// to LPG-td's on temporal domains.
struct Total {
    search: SearchKind,
    runs: usize,
    solved: usize,
    valid: usize,
    times: Vec<f64>,
    first_times: Vec<f64>,
    ratios: Vec<f64>,
}

struct Args {
    gbfs_heuristic: HeuristicKind,
    time_limit: Duration,
    /// A limit on expansions besides the time limit (`--max-nodes`).
    max_nodes: Option<u64>,
    domain: Option<String>,
    /// Only the instances of this file stem (`instance-6`).
    instance: Option<String>,
    searches: Vec<SearchKind>,
    /// The greedy searches' type-based exploration queue (`--no-exploration`: off).
    exploration: bool,
    /// The goal agenda of the greedy searches with LAMA (`--no-goal-agenda`: off).
    goal_agenda: bool,
    /// The greedy searches' continuation for a shorter schedule (`--no-continuation`:
    /// off).
    schedule_continuation: bool,
    /// Where to write the plans found (`--plans DIR`), if anywhere.
    plans: Option<PathBuf>,
}

fn parse_args() -> Result<Args, String> {
    let mut args = Args {
        gbfs_heuristic: HeuristicKind::Lama,
        time_limit: Duration::from_secs(10),
        max_nodes: None,
        domain: None,
        instance: None,
        searches: vec![
            SearchKind::AStar,
            SearchKind::Greedy,
            SearchKind::LazyGreedy,
        ],
        exploration: true,
        goal_agenda: true,
        schedule_continuation: true,
        plans: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = |name: &str| it.next().ok_or(format!("{name} needs a value"));
        match a.as_str() {
            "--time-limit" => {
                let v = value("--time-limit")?;
                let s: f64 = v
                    .parse()
                    .ok()
                    .filter(|s: &f64| s.is_finite() && *s > 0.0)
                    .ok_or(format!(
                        "--time-limit must be a positive number of seconds (got `{v}`)"
                    ))?;
                args.time_limit = Duration::from_secs_f64(s);
            }
            "--max-nodes" => {
                let v = value("--max-nodes")?;
                args.max_nodes = Some(v.parse().ok().filter(|&n: &u64| n > 0).ok_or(format!(
                    "--max-nodes must be a positive integer (got `{v}`)"
                ))?);
            }
            "--domain" => args.domain = Some(value("--domain")?),
            "--instance" => args.instance = Some(value("--instance")?),
            "--no-exploration" => args.exploration = false,
            "--plans" => args.plans = Some(PathBuf::from(value("--plans")?)),
            "--no-goal-agenda" => args.goal_agenda = false,
            "--no-continuation" => args.schedule_continuation = false,
            "--gbfs-heuristic" => {
                let v = value("--gbfs-heuristic")?;
                args.gbfs_heuristic = match v.as_str() {
                    "ff" => HeuristicKind::Ff,
                    "ff-plus-one" => HeuristicKind::FfPlusOne,
                    "lama" => HeuristicKind::Lama,
                    _ => {
                        return Err(format!(
                            "--gbfs-heuristic must be ff, ff-plus-one or lama (got `{v}`)"
                        ));
                    }
                };
            }
            "--search" => {
                let v = value("--search")?;
                args.searches = match v.as_str() {
                    "astar" => vec![SearchKind::AStar],
                    "gbfs" => vec![SearchKind::Greedy],
                    "lazy-gbfs" => vec![SearchKind::LazyGreedy],
                    _ => {
                        return Err(format!(
                            "--search must be astar, gbfs or lazy-gbfs (got `{v}`)"
                        ));
                    }
                };
            }
            other => return Err(format!("unknown argument `{other}`")),
        }
    }
    Ok(args)
}

fn corpus() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../pddl/tests/corpus/ipc-2002")
}

fn sorted_entries(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    v.sort();
    Ok(v)
}

fn run_one(
    domain_text: &str,
    problem_text: &str,
    search: SearchKind,
    args: &Args,
    val: Option<&Path>,
    name: &str,
) -> Result<Row, String> {
    let domain = tmpnav_pddl::parse_domain(domain_text, "domain.pddl")
        .map_err(|e| format!("{name}: {}", e.render()))?;
    let problem = tmpnav_pddl::parse_problem(problem_text, "problem.pddl")
        .map_err(|e| format!("{name}: {}", e.render()))?;
    let options = Options {
        search,
        heuristic: match search {
            SearchKind::AStar => HeuristicKind::LmCut,
            _ => args.gbfs_heuristic,
        },
        limits: Limits {
            time_limit: Some(args.time_limit),
            max_nodes: args.max_nodes,
            max_memory: Some(2 << 30),
            ..Limits::default()
        },
        threads: 1,
        exploration: args.exploration.then_some(0),
        ..Options::default()
    };
    let clock = Instant::now();
    let additions = tmpnav_task::Additions {
        goal_agenda: args.goal_agenda,
        schedule_continuation: args.schedule_continuation,
    };
    let (task, result) = tmpnav_task::solve_with(&domain, &problem, None, &options, additions)
        .map_err(|e| format!("{name}: {e}"))?;
    let wall = clock.elapsed().as_secs_f64();
    let first = match result.stats.first_plan_time {
        Some(t) => wall - (result.stats.time.saturating_sub(t)).as_secs_f64(),
        None => wall,
    };
    let mut row = Row {
        solved: false,
        wall,
        first,
        expanded: result.stats.expanded,
        cost: None,
        makespan: None,
        sequential_makespan: None,
        val: "-",
    };
    if let Outcome::Solved { plan, .. } = &result.outcome {
        let s = tmpnav_task::schedule::schedule(&task, plan).map_err(|e| format!("{name}: {e}"))?;
        row.solved = true;
        row.cost = Some(s.plan.metric);
        row.makespan = Some(s.plan.makespan);
        row.sequential_makespan = Some(s.sequential_makespan);
        if let Some(dir) = &args.plans {
            let file = dir.join(format!("{name}-{search:?}.plan"));
            let text = format!(
                "; as found\n{}; as scheduled\n{}",
                format_plan(&task, plan),
                format_plan(&task, &s.plan)
            );
            std::fs::write(&file, text).map_err(|e| format!("{}: {e}", file.display()))?;
        }
        if let Some(bin) = val {
            let text = format_plan(&task, &s.plan);
            let v = tmpnav_val::validate_texts(bin, name, domain_text, problem_text, &text);
            row.val = if !v.valid {
                "INVALID"
            } else if v
                .value
                .is_some_and(|x| (x - s.plan.metric).abs() <= 1e-3 * x.abs().max(1.0))
            {
                "valid"
            } else {
                "valid, other metric"
            };
        }
    }
    Ok(row)
}

fn opt(v: Option<f64>) -> String {
    v.map_or("-".to_owned(), |x| format!("{x:.3}"))
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    })
}

fn main() -> ExitCode {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let val = tmpnav_val::find_bin_dir();
    if val.is_none() {
        println!("VAL not found (set VAL_BIN or run `cargo xtask test` once): plans not checked");
    }
    let lpg = lpg_figures();
    let families = match sorted_entries(&corpus()) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    println!(
        "IPC-2002 (crates/pddl/tests/corpus/ipc-2002), {} s per instance and search, release; \
         LPG-td: measured, first plan (lpg -n 1), see crates/task/examples/measure_lpg_td.sh",
        args.time_limit.as_secs_f64()
    );
    println!(
        "{:<28} {:<11} {:<5} | {:>6} {:>8} {:>8} {:>9} {:>10} {:>9} {:>9} {:<7} | {:>7} {:>9} {:>9}",
        "domain",
        "instance",
        "srch",
        "solved",
        "time_s",
        "first_s",
        "expanded",
        "cost",
        "makespan",
        "seq_mksp",
        "VAL",
        "lpg_s",
        "lpg_mksp",
        "lpg_cost"
    );
    let mut totals: Vec<Total> = args
        .searches
        .iter()
        .map(|&search| Total {
            search,
            runs: 0,
            solved: 0,
            valid: 0,
            times: Vec::new(),
            first_times: Vec::new(),
            ratios: Vec::new(),
        })
        .collect();
    let mut failed = false;
    for family in families.iter().filter(|f| f.is_dir()) {
        let fname = family
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if args
            .domain
            .as_ref()
            .is_some_and(|d| !fname.contains(d.as_str()))
        {
            continue;
        }
        let domain_text = match std::fs::read_to_string(family.join("domain.pddl")) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("error: {}: {e}", family.display());
                return ExitCode::FAILURE;
            }
        };
        let instances = match sorted_entries(family) {
            Ok(v) => v,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        };
        for inst in instances.iter().filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("instance-"))
                && args.instance.as_ref().is_none_or(|i| {
                    p.file_stem()
                        .is_some_and(|s| s.to_string_lossy() == i.as_str())
                })
        }) {
            let iname = inst
                .file_stem()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let problem_text = match std::fs::read_to_string(inst) {
                Ok(t) => t,
                Err(e) => {
                    eprintln!("error: {}: {e}", inst.display());
                    return ExitCode::FAILURE;
                }
            };
            let l = lpg
                .iter()
                .find(|((d, i), _)| *d == fname && *i == iname)
                .and_then(|(_, r)| r.as_ref());
            for total in totals.iter_mut() {
                let search = total.search;
                let name = format!("{fname}-{iname}");
                let row = match run_one(
                    &domain_text,
                    &problem_text,
                    search,
                    &args,
                    val.as_deref(),
                    &name,
                ) {
                    Ok(r) => r,
                    Err(e) => {
                        println!("{fname:<28} {iname:<11} error: {e}");
                        failed = true;
                        continue;
                    }
                };
                let sname = match search {
                    SearchKind::AStar => "astar",
                    SearchKind::LazyGreedy => "lazy",
                    _ => "gbfs",
                };
                println!(
                    "{:<28} {:<11} {:<5} | {:>6} {:>8.3} {:>8} {:>9} {:>10} {:>9} {:>9} {:<7} | {:>7} {:>9} {:>9}",
                    fname,
                    iname,
                    sname,
                    if row.solved { "yes" } else { "no" },
                    row.wall,
                    if row.solved {
                        format!("{:.3}", row.first)
                    } else {
                        "-".to_owned()
                    },
                    row.expanded,
                    opt(row.cost),
                    opt(row.makespan),
                    opt(row.sequential_makespan),
                    row.val,
                    l.map_or("-".to_owned(), |l| format!("{:.3}", l.wall)),
                    l.map_or("-".to_owned(), |l| format!("{:.3}", l.makespan)),
                    l.map_or("-".to_owned(), |l| format!("{:.3}", l.metric)),
                );
                if row.val == "INVALID" {
                    failed = true;
                }
                total.runs += 1;
                if row.solved {
                    total.solved += 1;
                }
                if row.val == "valid" {
                    total.valid += 1;
                }
                total
                    .times
                    .push(if row.solved { row.wall } else { f64::INFINITY });
                total
                    .first_times
                    .push(if row.solved { row.first } else { f64::INFINITY });
                if let (Some(m), Some(l), true) = (row.makespan, l, fname.contains("-time-"))
                    && l.makespan > 0.0
                {
                    total.ratios.push(m / l.makespan);
                }
            }
        }
    }
    println!();
    for Total {
        search,
        runs,
        solved,
        valid,
        times,
        first_times,
        ratios,
    } in &totals
    {
        let costs = match args.gbfs_heuristic {
            HeuristicKind::Ff => "h_FF",
            HeuristicKind::Lama => "LAMA: h_FF costs + 1 and landmark count",
            _ => "h_FF, costs + 1",
        };
        let sname = match search {
            SearchKind::AStar => "A* (LM-cut)".to_owned(),
            SearchKind::LazyGreedy => format!("lazy GBFS ({costs})"),
            _ => format!("GBFS ({costs})"),
        };
        let show = |m: Option<f64>| {
            m.map_or("-".to_owned(), |m| {
                if m.is_finite() {
                    format!("{m:.3} s")
                } else {
                    "above the limit".to_owned()
                }
            })
        };
        let max_ratio = ratios.iter().copied().fold(f64::NAN, f64::max);
        let over = ratios.iter().filter(|&&r| r > 1.2).count();
        println!(
            "{sname}: solved {solved}/{runs}, VAL-valid with the reported metric {valid}; median time {} (to the first plan {}; unsolved counted as above the limit); temporal makespan / LPG-td's: median {}, max {} over {} instances both solved, {over} above 1.2",
            show(median(times.clone())),
            show(median(first_times.clone())),
            opt(median(ratios.clone())),
            if max_ratio.is_nan() {
                "-".to_owned()
            } else {
                format!("{max_ratio:.3}")
            },
            ratios.len()
        );
    }
    let lpg_times: Vec<f64> = lpg
        .iter()
        .filter(|((d, i), _)| {
            args.domain.as_ref().is_none_or(|s| d.contains(s.as_str()))
                && args.instance.as_ref().is_none_or(|s| i == s)
        })
        .map(|(_, r)| r.as_ref().map_or(f64::INFINITY, |r| r.wall))
        .collect();
    let lpg_solved = lpg_times.iter().filter(|t| t.is_finite()).count();
    println!(
        "LPG-td (measured): solved and VAL-valid {lpg_solved}/{}; median wall time {}",
        lpg_times.len(),
        median(lpg_times).map_or("-".to_owned(), |m| if m.is_finite() {
            format!("{m:.3} s")
        } else {
            "above 60 s".to_owned()
        })
    );
    if failed {
        eprintln!("error: a plan failed VAL or an instance could not be run");
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}
