//! Every alternative of one attachment call (ABI 1.1's answer sets, through
//! [`Attachment::evaluate_alternatives`]): the search makes each feasible one a successor,
//! and the plan output asks again, with motion plans, for the one a plan step took.
//!
//! The planner asks for everything (floor 0, no ceiling). An attachment may still leave
//! alternatives out, saying a lower bound on their weighted cost (`omitted_bound`); the
//! planner then asks again from that bound as the floor, until the set is complete, so
//! that the search's optimum is over all alternatives. The bound must grow from one answer
//! set to the next, and [`MAX_ANSWER_SETS`] sets per call are the most asked for; either
//! broken promise is an error naming the attachment, never a silently partial answer.

use crate::attachment::{Alternative, Attachment, AttachmentError, Call, Request};

/// Most answer sets asked for one call before the attachment's paging is given up as an
/// error.
pub const MAX_ANSWER_SETS: usize = 64;

/// Every alternative of `call`, in the attachment's order (the answer sets' items one
/// after another), asked with the operator's `cost_weights` (see
/// [`crate::costs::indirect_weights`]).
pub fn gather(
    attachment: &dyn Attachment,
    call: &Call<'_>,
    cost_weights: &[f64],
    want_motion_plans: bool,
) -> Result<Vec<Alternative>, AttachmentError> {
    let fail = |message: String| AttachmentError {
        attachment: attachment.name().to_owned(),
        call: "evaluate_alternatives".to_owned(),
        message,
    };
    let mut request = Request {
        want_motion_plans,
        ..Request::everything(cost_weights.to_vec())
    };
    let mut items = Vec::new();
    for _ in 0..MAX_ANSWER_SETS {
        let set = attachment.evaluate_alternatives(call, &request)?;
        items.extend(set.items);
        if set.complete || set.omitted_bound == f64::INFINITY {
            return Ok(items);
        }
        if request.cost_weights.is_empty() {
            return Err(fail(format!(
                "left alternatives out (omitted_bound {}) although the planner passed no cost \
                 weights, so it cannot ask for the rest",
                set.omitted_bound
            )));
        }
        if set.omitted_bound.is_nan() || set.omitted_bound <= request.floor {
            return Err(fail(format!(
                "left alternatives out with omitted_bound {}, not above the floor {} it was \
                 asked from: asking again would not progress",
                set.omitted_bound, request.floor
            )));
        }
        request.floor = set.omitted_bound;
    }
    Err(fail(format!(
        "not supported: still incomplete after {MAX_ANSWER_SETS} answer sets for one call"
    )))
}
