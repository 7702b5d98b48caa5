//! The motion-cost plugin `config3`, paper configuration 3: Euclidean distance + c_sigma + c_sigma_g on the belief roadmap, feasible iff c_sigma_g <= eta
//! (DESIGN.md §4). Everything is in `tmpnav-belief-plugin`; this library only picks the
//! configuration and exports the plugin table.

tmpnav_belief_plugin::configuration!(
    Config3,
    c"config3",
    DistanceAndUncertainty,
    c"paper configuration 3: Euclidean distance + c_sigma + c_sigma_g on the belief roadmap, feasible iff c_sigma_g <= eta"
);
