//! Angle wrapping.

use std::f64::consts::{PI, TAU};

/// Wraps an angle to the half-open interval (-π, π].
///
/// Every heading and bearing in tmpnav goes through this function, so that -π never
/// appears and a bearing difference is always the short way round.
pub fn wrap_angle(angle: f64) -> f64 {
    if !angle.is_finite() {
        return angle;
    }
    let mut wrapped = angle.rem_euclid(TAU); // in [0, 2π)
    if wrapped > PI {
        wrapped -= TAU;
    }
    wrapped
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_into_half_open_interval() {
        assert_eq!(wrap_angle(0.0), 0.0);
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-3.0 * PI / 2.0) - PI / 2.0).abs() < 1e-12);
        assert!((wrap_angle(TAU + 0.25) - 0.25).abs() < 1e-12);
        assert!((wrap_angle(-0.25 - 4.0 * TAU) + 0.25).abs() < 1e-12);
        for i in -1000..1000 {
            let w = wrap_angle(f64::from(i) * 0.0137);
            assert!(w > -PI && w <= PI, "{w}");
        }
    }
}
