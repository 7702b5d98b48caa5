//! The motion-cost plugin `config1`, paper configuration 1: path length on the roadmap, always feasible
//! (DESIGN.md §4). Everything is in `tmpnav-belief-plugin`; this library only picks the
//! configuration and exports the plugin table.

tmpnav_belief_plugin::configuration!(
    Config1,
    c"config1",
    PathLength,
    c"paper configuration 1: path length on the roadmap, always feasible"
);
