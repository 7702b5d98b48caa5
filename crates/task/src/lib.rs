//! Task planner for tmpnav.
//!
//! Owns: grounding a parsed PDDL domain and problem, the search state (facts, numeric
//! fluents, attachment state), heuristics, A* / weighted A* / greedy search, the sequential
//! schedule of durative actions, the plan validator, and the [`attachment::Attachment`]
//! trait through which semantic attachments (motion-cost plugins) are called.
//! It knows nothing of geometry and nothing of the plugin ABI: `tmpnav-host` adapts a
//! loaded plugin to [`attachment::Attachment`].

pub mod attachment;
pub mod costs;
pub mod heuristic;
pub mod search;
pub mod task;
