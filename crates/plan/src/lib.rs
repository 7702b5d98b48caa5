//! One task-motion planning run, end to end: load a motion-cost plugin through
//! `tmpnav-host`, start it on a scenario, run the task planner with it as the semantic
//! attachment, collect the motion plan behind every navigation action, and describe the
//! result as `plan.json` (schema: `docs/plan-json.md`) and as an SVG picture.
//!
//! `tmpnav plan` is a thin layer over [`Session`] and [`Session::plan`]; the benchmark
//! `bench-configs` (in `src/bin`) uses the same calls, in-process, so that it exercises the
//! runtime swap of plugins the CLI offers.

mod json;
pub mod nav2;
mod picture;
mod run;

pub use json::{PLAN_FORMAT, plan_json};
pub use picture::{draw_plan, draw_routes};
pub use run::belief_defaults;
pub use run::{
    Metered, NavStep, PlanError, PlanRun, Segment, Session, Status, Timings, load_problem,
};
