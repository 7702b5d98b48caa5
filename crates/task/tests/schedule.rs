//! Concurrent schedules of IPC-2002 temporal instances (crates/pddl/tests/corpus): each
//! sequential plan of greedy best-first search is lifted to a partial order and scheduled;
//! VAL (`-t 0.001`) and the lifted validator accept every schedule with the metric the
//! scheduler reports, and an independent check (arithmetic on the output alone) confirms
//! that every ordering of the partial order holds ε apart and that the makespan is the
//! last end and no longer than the sequential one.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::PathBuf;
use tmpnav_task::heuristic::HeuristicKind;
use tmpnav_task::plan_output::format_plan;
use tmpnav_task::schedule::{Snap, schedule};
use tmpnav_task::search::{Options, Outcome, SearchKind};

fn text(rel: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../pddl/tests/corpus/ipc-2002")
        .join(rel);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn ipc_2002_temporal_schedules_pass_val_keep_their_orderings_and_are_no_longer() {
    let bin = tmpnav_val::require();
    let mut shortened = 0;
    let instances = [
        ("driverlog-time-automatic", "instance-6"),
        ("rovers-time-automatic", "instance-5"),
        ("satellite-time-automatic", "instance-6"),
        ("zenotravel-time-automatic", "instance-5"),
        ("depots-time-automatic", "instance-7"),
    ];
    for (family, instance) in instances {
        let name = format!("{family} {instance}");
        let d = text(&format!("{family}/domain.pddl"));
        let p = text(&format!("{family}/{instance}.pddl"));
        let (domain, problem) = common::parse_checked(&d, &p);
        let options = Options {
            search: SearchKind::Greedy,
            heuristic: HeuristicKind::Ff,
            ..Options::default()
        };
        let (task, result) = tmpnav_task::solve(&domain, &problem, None, &options).unwrap();
        let Outcome::Solved { plan, .. } = result.outcome else {
            panic!("{name}: {:?}", result.outcome)
        };
        let s = schedule(&task, &plan).unwrap();

        // The independent check: times and durations of the output only.
        let steps = &s.plan.steps;
        assert_eq!(steps.len(), plan.steps.len(), "{name}");
        let at = |(i, snap): (usize, Snap)| match snap {
            Snap::Start => steps[i].start,
            Snap::End => steps[i].start + steps[i].duration,
        };
        for o in &s.orderings {
            assert!(
                o.before.0 < o.after.0,
                "{name}: {o:?} against the plan's order"
            );
            assert!(
                at(o.after) - at(o.before) >= 0.001 - 1e-9,
                "{name}: {o:?} not kept: {} then {}",
                at(o.before),
                at(o.after)
            );
        }
        for (a, b) in steps.iter().zip(&plan.steps) {
            assert_eq!(a.op, b.op, "{name}: steps keep the plan's order");
            assert_eq!(a.duration, b.duration, "{name}: durations unchanged");
            assert!(a.start >= 0.0 && a.start <= b.start + 1e-9, "{name}");
        }
        let last_end = steps
            .iter()
            .map(|st| st.start + st.duration)
            .fold(0.0, f64::max);
        assert!((s.plan.makespan - last_end).abs() < 1e-9, "{name}");
        assert!(s.plan.makespan <= plan.makespan + 1e-9, "{name}");
        assert_eq!(s.sequential_makespan, plan.makespan);
        if s.plan.makespan < plan.makespan - 1.0 {
            shortened += 1;
        }

        // Valid, with the metric reported.
        let out = format_plan(&task, &s.plan);
        let ours = common::validate_lifted(&domain, &problem, &out)
            .unwrap_or_else(|e| panic!("{name}: {e}\n{out}"));
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-3 * a.abs().max(1.0);
        assert!(
            close(ours.metric, s.plan.metric),
            "{name}: {} vs {}",
            ours.metric,
            s.plan.metric
        );
        assert!(
            close(ours.makespan, s.plan.makespan),
            "{name}: {} vs {}",
            ours.makespan,
            s.plan.makespan
        );
        if let Some(bin) = &bin {
            let v = tmpnav_val::validate_texts(
                bin,
                &format!("{family}-{instance}-sched"),
                &d,
                &p,
                &out,
            );
            assert!(v.valid, "{name}: {}\n{out}", v.output);
            let value = v.value.unwrap();
            assert!(
                close(value, s.plan.metric),
                "{name}: VAL {value}, scheduled {}",
                s.plan.metric
            );
        }
    }
    // Two trucks, two rovers, two satellites, planes, hoists: all but none overlap.
    assert!(
        shortened >= 4,
        "only {shortened} of {} schedules shorter",
        instances.len()
    );
}
