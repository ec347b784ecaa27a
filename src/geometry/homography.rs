//! Plane-to-image homography by the normalized direct linear transform (Hartley & Zisserman,
//! *Multiple View Geometry*, 2nd ed., Alg. 4.2): both point sets are translated to their
//! centroid and scaled to a mean distance of √2, the 2N×9 system is solved by SVD, and the
//! result is de-normalized. Needs 4 or more correspondences, no three source points collinear.

use nalgebra::{DMatrix, Matrix3, Point2, Vector3};
use thiserror::Error;

/// Why a homography could not be estimated.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum HomographyError {
    #[error("a homography needs at least 4 point pairs, got {actual}")]
    InsufficientCorrespondences { actual: usize },
    #[error("the point lists differ in length ({sources} plane points, {images} image points)")]
    MismatchedLengths { sources: usize, images: usize },
    #[error("a point is not a finite number")]
    NonFinite,
    #[error("the points are degenerate (repeated or collinear): no unique homography")]
    Degenerate,
}

/// Estimates H with `point_in_image ~ H · point_on_plane` (homogeneous).
pub fn estimate_homography(
    points_on_plane: &[Point2<f64>],
    points_in_image: &[Point2<f64>],
) -> Result<Matrix3<f64>, HomographyError> {
    if points_on_plane.len() != points_in_image.len() {
        return Err(HomographyError::MismatchedLengths {
            sources: points_on_plane.len(),
            images: points_in_image.len(),
        });
    }
    let n = points_on_plane.len();
    if n < 4 {
        return Err(HomographyError::InsufficientCorrespondences { actual: n });
    }
    if points_on_plane
        .iter()
        .chain(points_in_image)
        .any(|p| !p.x.is_finite() || !p.y.is_finite())
    {
        return Err(HomographyError::NonFinite);
    }
    let (t_plane, plane) = normalize(points_on_plane).ok_or(HomographyError::Degenerate)?;
    let (t_image, image) = normalize(points_in_image).ok_or(HomographyError::Degenerate)?;

    let rows = (2 * n).max(9);
    let mut a = DMatrix::<f64>::zeros(rows, 9);
    for (i, (p, q)) in plane.iter().zip(&image).enumerate() {
        let (x, y, u, v) = (p.x, p.y, q.x, q.y);
        let r = 2 * i;
        a.row_mut(r)
            .copy_from_slice(&[-x, -y, -1.0, 0.0, 0.0, 0.0, u * x, u * y, u]);
        a.row_mut(r + 1)
            .copy_from_slice(&[0.0, 0.0, 0.0, -x, -y, -1.0, v * x, v * y, v]);
    }
    let svd = a.svd(false, true);
    let v_t = svd.v_t.ok_or(HomographyError::Degenerate)?;
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&i, &j| svd.singular_values[i].total_cmp(&svd.singular_values[j]));
    let (smallest, second) = (order[0], order[1]);
    // A second (near-)zero singular value means a family of solutions: degenerate points.
    if svd.singular_values[second] < 1e-9 * svd.singular_values[order[8]] {
        return Err(HomographyError::Degenerate);
    }
    let h = v_t.row(smallest);
    let h_normalized = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
    let t_image_inv = t_image.try_inverse().ok_or(HomographyError::Degenerate)?;
    let mut homography = t_image_inv * h_normalized * t_plane;
    let scale = homography[(2, 2)];
    let norm = homography.norm();
    if !(norm.is_finite() && norm > 0.0) {
        return Err(HomographyError::Degenerate);
    }
    homography /= if scale.abs() > 1e-12 * norm {
        scale
    } else {
        norm
    };
    if homography.determinant().abs() < 1e-15 * homography.norm().powi(3) {
        return Err(HomographyError::Degenerate);
    }
    Ok(homography)
}

/// Applies H to a plane point; `None` when it maps to infinity.
pub fn apply_homography(h: &Matrix3<f64>, p: &Point2<f64>) -> Option<Point2<f64>> {
    let q = h * Vector3::new(p.x, p.y, 1.0);
    if q.z.abs() < 1e-15 {
        return None;
    }
    Some(Point2::new(q.x / q.z, q.y / q.z))
}

/// Similarity that moves the centroid to 0 and the mean distance to √2, and the moved points.
fn normalize(points: &[Point2<f64>]) -> Option<(Matrix3<f64>, Vec<Point2<f64>>)> {
    let n = points.len() as f64;
    let centroid = points
        .iter()
        .fold(Vector3::zeros(), |acc, p| acc + Vector3::new(p.x, p.y, 0.0))
        / n;
    let mean_distance = points
        .iter()
        .map(|p| ((p.x - centroid.x).powi(2) + (p.y - centroid.y).powi(2)).sqrt())
        .sum::<f64>()
        / n;
    if !(mean_distance.is_finite() && mean_distance > 1e-12) {
        return None;
    }
    let s = std::f64::consts::SQRT_2 / mean_distance;
    let t = Matrix3::new(
        s,
        0.0,
        -s * centroid.x,
        0.0,
        s,
        -s * centroid.y,
        0.0,
        0.0,
        1.0,
    );
    let moved = points
        .iter()
        .map(|p| Point2::new(s * (p.x - centroid.x), s * (p.y - centroid.y)))
        .collect();
    Some((t, moved))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Vec<Point2<f64>> {
        vec![
            Point2::new(0.0, 0.0),
            Point2::new(4.0, 0.0),
            Point2::new(4.0, 3.0),
            Point2::new(0.0, 3.0),
        ]
    }

    #[test]
    fn recovers_a_known_homography_from_four_points() {
        let truth = Matrix3::new(120.0, -30.0, 800.0, 10.0, 40.0, 600.0, 0.01, 0.05, 1.0);
        let plane = square();
        let image: Vec<_> = plane
            .iter()
            .map(|p| apply_homography(&truth, p).unwrap())
            .collect();
        let h = estimate_homography(&plane, &image).unwrap();
        for (p, q) in plane.iter().zip(&image) {
            assert!((apply_homography(&h, p).unwrap() - q).norm() < 1e-8);
        }
        assert!((h - truth).norm() / truth.norm() < 1e-9);
    }

    #[test]
    fn rejects_collinear_repeated_and_too_few_points() {
        let line: Vec<_> = (0..4)
            .map(|i| Point2::new(i as f64, 2.0 * i as f64))
            .collect();
        assert_eq!(
            estimate_homography(&line, &square()),
            Err(HomographyError::Degenerate)
        );
        let same = vec![Point2::new(1.0, 1.0); 4];
        assert_eq!(
            estimate_homography(&square(), &same),
            Err(HomographyError::Degenerate)
        );
        assert_eq!(
            estimate_homography(&square()[..3], &square()[..3]),
            Err(HomographyError::InsufficientCorrespondences { actual: 3 })
        );
        let mut nan = square();
        nan[2].x = f64::NAN;
        assert_eq!(
            estimate_homography(&square(), &nan),
            Err(HomographyError::NonFinite)
        );
    }
}
