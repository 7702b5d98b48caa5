//! The greedy searches' continuation for a shorter schedule: on temporal IPC-2002
//! instances (one through the goal agenda) the plan kept passes VAL scheduled, its
//! scheduled metric is no worse than that of the first plan (the plan returned without the
//! continuation), and the times reported are in order; the continuation's length follows
//! its rule.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::corpus;

use std::time::Duration;
use tmpnav_task::heuristic::HeuristicKind;
use tmpnav_task::plan_output::format_plan;
use tmpnav_task::schedule::schedule;
use tmpnav_task::schedule_continuation::{continuation_nodes, continuation_time};
use tmpnav_task::search::{Limits, Options, Outcome, SearchKind};
use tmpnav_task::{Additions, solve_with};

#[test]
fn the_continuation_keeps_a_schedule_no_longer_than_the_first_and_val_accepts_it() {
    let Some(val) = tmpnav_val::require() else {
        return;
    };
    // (satellite-time 4 has a goal agenda: the continuation follows the agenda's plan.)
    for (family, instance, goal_agenda) in [
        ("zenotravel-time-automatic", "instance-4", false),
        ("rovers-time-automatic", "instance-4", false),
        ("satellite-time-automatic", "instance-4", true),
    ] {
        let dt = corpus(&format!("ipc-2002/{family}/domain.pddl"));
        let pt = corpus(&format!("ipc-2002/{family}/{instance}.pddl"));
        let (domain, problem) = common::parse_checked(&dt, &pt);
        for search in [SearchKind::Greedy, SearchKind::LazyGreedy] {
            let options = Options {
                search,
                heuristic: HeuristicKind::Lama,
                limits: Limits {
                    time_limit: Some(Duration::from_secs(20)),
                    ..Limits::default()
                },
                threads: 1,
                ..Options::default()
            };
            let run = |schedule_continuation| {
                let additions = Additions {
                    goal_agenda,
                    schedule_continuation,
                };
                let (task, result) =
                    solve_with(&domain, &problem, None, &options, additions).unwrap();
                let Outcome::Solved { plan, .. } = &result.outcome else {
                    panic!("{family} {instance} {search:?}: not solved")
                };
                let scheduled = schedule(&task, plan).unwrap();
                (task, result.stats, scheduled)
            };
            let (_, first_stats, first) = run(false);
            assert!(first_stats.first_plan_time.is_none());
            let (task, stats, kept) = run(true);
            let (t1, tk) = (
                stats.first_plan_time.unwrap(),
                stats.kept_plan_time.unwrap(),
            );
            assert!(
                t1 <= tk && tk <= stats.time,
                "{t1:?} {tk:?} {:?}",
                stats.time
            );
            assert!(
                kept.plan.metric <= first.plan.metric + 1e-6,
                "{family} {instance} {search:?}: kept {} above the first plan's {}",
                kept.plan.metric,
                first.plan.metric
            );
            let text = format_plan(&task, &kept.plan);
            let name = format!("continuation-{family}-{instance}-{search:?}");
            let v = tmpnav_val::validate_texts(&val, &name, &dt, &pt, &text);
            assert!(
                v.valid,
                "{family} {instance} {search:?}: VAL rejects\n{text}"
            );
            let value = v.value.unwrap();
            assert!((value - kept.plan.metric).abs() <= 1e-3 * value.abs().max(1.0));
        }
    }
}

#[test]
fn the_continuation_lasts_twice_the_first_plan_within_its_bounds() {
    assert_eq!(continuation_nodes(10), 1_000);
    assert_eq!(continuation_nodes(3_000), 6_000);
    assert_eq!(continuation_nodes(1_000_000), 100_000);
    // Under a limit, at most a tenth of the time it leaves; none without one.
    let ms = Duration::from_millis;
    assert_eq!(continuation_time(ms(300), None), None);
    assert_eq!(continuation_time(ms(300), Some(ms(10_000))), Some(ms(970)));
    assert_eq!(continuation_time(ms(10_000), Some(ms(10_000))), Some(ms(0)));
}

/// With a node limit, the agenda, the continuation after its plan and any fallback
/// together expand no more than the limit (satellite-time 4 goes through the agenda and
/// then the continuation's search from the start).
#[test]
fn the_node_limit_holds_for_the_agenda_and_the_continuation_together() {
    let dt = corpus("ipc-2002/satellite-time-automatic/domain.pddl");
    let pt = corpus("ipc-2002/satellite-time-automatic/instance-4.pddl");
    let (domain, problem) = common::parse_checked(&dt, &pt);
    let options = |max_nodes| Options {
        search: SearchKind::Greedy,
        heuristic: HeuristicKind::Lama,
        limits: Limits {
            max_nodes,
            ..Limits::default()
        },
        threads: 1,
        ..Options::default()
    };
    let additions = Additions {
        goal_agenda: true,
        schedule_continuation: true,
    };
    let (_, free) = solve_with(&domain, &problem, None, &options(None), additions).unwrap();
    let spent = free.stats.expanded;
    assert!(spent > 100, "only {spent} expanded");
    for max in [spent / 4, spent / 2, spent - 1] {
        let (_, limited) =
            solve_with(&domain, &problem, None, &options(Some(max)), additions).unwrap();
        assert!(
            limited.stats.expanded <= max,
            "{} expanded with a limit of {max}",
            limited.stats.expanded
        );
    }
}
