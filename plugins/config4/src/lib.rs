//! The motion-cost plugin `config4`, paper configuration 4: c_sigma + c_sigma_g on the belief roadmap, feasible iff c_sigma_g <= eta
//! (DESIGN.md §4). Everything is in `tmpnav-belief-plugin`; this library only picks the
//! configuration and exports the plugin table.

tmpnav_belief_plugin::configuration!(
    Config4,
    c"config4",
    Uncertainty,
    c"paper configuration 4: c_sigma + c_sigma_g on the belief roadmap, feasible iff c_sigma_g <= eta"
);
