//! Rotation helpers: angles between rotations, safe interpolation, SVD orthonormalization.
//!
//! nalgebra's `Rotation3::slerp` panics for rotations 180° apart; [`slerp_rotation`] uses
//! `try_slerp` and falls back to the nearer end point in that (physically meaningless) case.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// The angle in degrees of the rotation that takes `a` to `b`.
/// Uses atan2 of the skew and symmetric parts, which stays accurate (and finite) near 0°
/// where acos of the trace does not.
pub fn angle_between_deg(a: &Rotation3<f64>, b: &Rotation3<f64>) -> f64 {
    let m = (a.inverse() * b).into_inner();
    let skew = Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    );
    let cosine = (m.trace() - 1.0) / 2.0;
    (skew.norm() / 2.0).atan2(cosine).to_degrees()
}

/// Spherical interpolation from `a` (s = 0) to `b` (s = 1) along the shorter arc.
pub fn slerp_rotation(a: &Rotation3<f64>, b: &Rotation3<f64>, s: f64) -> Rotation3<f64> {
    let qa = UnitQuaternion::from_rotation_matrix(a);
    let qb = UnitQuaternion::from_rotation_matrix(b);
    match qa.try_slerp(&qb, s, 1e-12) {
        Some(q) => q.to_rotation_matrix(),
        None if s < 0.5 => *a,
        None => *b,
    }
}

/// The rotation nearest to `m` in the Frobenius sense (U·Vᵀ of its SVD, with det +1).
/// `None` when `m` is not finite or the SVD fails.
pub fn nearest_rotation(m: &Matrix3<f64>) -> Option<Rotation3<f64>> {
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    let svd = m.svd(true, true);
    let u = svd.u?;
    let v_t = svd.v_t?;
    let mut d = Matrix3::identity();
    if (u * v_t).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    Some(Rotation3::from_matrix_unchecked(u * d * v_t))
}

/// `Rotation3` from a rotation vector (axis × angle in radians).
pub fn rotation_from_vector(v: &Vector3<f64>) -> Rotation3<f64> {
    Rotation3::new(*v)
}

/// The rotation vector (axis × angle in radians) of `r`.
/// Goes through the quaternion: `Rotation3::scaled_axis` returns zero at 180°.
pub fn rotation_to_vector(r: &Rotation3<f64>) -> Vector3<f64> {
    UnitQuaternion::from_rotation_matrix(r).scaled_axis()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slerp_halfway_and_at_180_degrees_does_not_panic() {
        let a = Rotation3::identity();
        let b = Rotation3::from_axis_angle(&Vector3::z_axis(), 1.0);
        let half = slerp_rotation(&a, &b, 0.5);
        assert!((half.angle() - 0.5).abs() < 1e-12);
        let opposite = Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
        let _ = slerp_rotation(&a, &opposite, 0.3);
    }

    #[test]
    fn rotation_vectors_round_trip_including_180_degrees() {
        for (axis, angle) in [
            (Vector3::x_axis(), std::f64::consts::PI),
            (Vector3::z_axis(), 0.3),
        ] {
            let r = Rotation3::from_axis_angle(&axis, angle);
            let back = rotation_from_vector(&rotation_to_vector(&r));
            assert!(angle_between_deg(&r, &back) < 1e-9, "{angle}");
        }
    }

    #[test]
    fn nearest_rotation_of_a_perturbed_rotation_is_close_and_orthonormal() {
        let r = Rotation3::from_euler_angles(0.3, -0.2, 1.1);
        let noisy = r.matrix() + Matrix3::from_element(1e-3);
        let fixed = nearest_rotation(&noisy).unwrap();
        assert!((fixed.matrix().determinant() - 1.0).abs() < 1e-12);
        assert!(angle_between_deg(&fixed, &r) < 0.2);
        assert!(nearest_rotation(&Matrix3::from_element(f64::NAN)).is_none());
    }
}
