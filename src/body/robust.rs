//! The penalty shapes of the fit's residuals: a one-sided hinge with a rounded corner (joint
//! limits, the floor, depth hints) and Huber's loss (the foot contact), each with its slope
//! for the analytic Jacobians.

/// max(0, x) with its corner rounded (quadratic over 0..1, then linear): 0 inside the
/// constraint, and smooth, so that Levenberg–Marquardt's linear model sees a constraint
/// tighten as a step approaches it instead of meeting a corner.
pub fn smooth_hinge(x: f64) -> f64 {
    const WIDTH: f64 = 1.0;
    if x <= 0.0 {
        0.0
    } else if x < WIDTH {
        x * x / (2.0 * WIDTH)
    } else {
        x - WIDTH / 2.0
    }
}

/// The derivative of [`smooth_hinge`].
pub fn smooth_hinge_slope(x: f64) -> f64 {
    x.clamp(0.0, 1.0)
}

/// Where Huber's loss turns from quadratic to linear, in σ.
pub const HUBER_K: f64 = 3.0;

/// A residual whose square is Huber's loss: quadratic cost up to [`HUBER_K`] σ, linear
/// beyond.
pub fn huber(r: f64) -> f64 {
    if r.abs() <= HUBER_K {
        r
    } else {
        r.signum() * (2.0 * HUBER_K * r.abs() - HUBER_K * HUBER_K).sqrt()
    }
}

/// The derivative of [`huber`].
pub fn huber_slope(r: f64) -> f64 {
    if r.abs() <= HUBER_K {
        1.0
    } else {
        HUBER_K / (2.0 * HUBER_K * r.abs() - HUBER_K * HUBER_K).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_slopes_are_the_derivatives() {
        for x in [-2.0, -0.5, 0.25, 0.75, 1.5, 2.9, 3.1, 7.0, -7.0] {
            let h = 1e-6;
            let hinge = (smooth_hinge(x + h) - smooth_hinge(x - h)) / (2.0 * h);
            assert!((hinge - smooth_hinge_slope(x)).abs() < 1e-6, "hinge at {x}");
            let loss = (huber(x + h) - huber(x - h)) / (2.0 * h);
            assert!((loss - huber_slope(x)).abs() < 1e-6, "huber at {x}");
        }
        assert_eq!(smooth_hinge(-1.0), 0.0);
        assert_eq!(huber(2.0), 2.0);
    }
}
