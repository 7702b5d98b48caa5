//! Caps on what a plugin may hand out, so that a broken plugin produces an error instead
//! of exhausting memory. They are far above what a motion-cost plugin needs: a belief
//! state is a few hundred bytes, a motion plan a few thousand waypoints.

/// Largest attachment state or state key, in bytes (1 MiB).
pub const MAX_STATE_BYTES: usize = 1 << 20;
/// Most waypoints in one motion plan.
pub const MAX_WAYPOINTS: usize = 1 << 20;
/// Longest error message read from a plugin, in bytes.
pub const MAX_MESSAGE_BYTES: usize = 1 << 16;
/// Longest plugin name, version, description, fluent name or instantiation label.
pub const MAX_NAME_BYTES: usize = 4096;
/// Most indirect fluents one plugin may declare.
pub const MAX_FLUENTS: usize = 64;
/// Most alternatives in one answer set (ABI 1.1).
pub const MAX_ALTERNATIVES: usize = 1 << 16;
/// Most steps in one step set (ABI 1.2).
pub const MAX_STEPS: usize = 1 << 16;
/// Most calls in one step family (ABI 1.4): the targets of one action from one state. The
/// host asks a larger family call by call (`evaluate_steps`), with the same steps.
pub const MAX_FAMILY: usize = 1 << 12;
