//! The motion-cost plugin `config2`, paper configuration 2: Euclidean distance to the nearest instantiation, no motion planning
//! (DESIGN.md §4). Everything is in `tmpnav-belief-plugin`; this library only picks the
//! configuration and exports the plugin table.

tmpnav_belief_plugin::configuration!(
    Config2,
    c"config2",
    StraightLine,
    c"paper configuration 2: Euclidean distance to the nearest instantiation, no motion planning"
);
